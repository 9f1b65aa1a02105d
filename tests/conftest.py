"""Shared fixtures: the project's FMUs are built once per test session (ensure_fmu rebuilds stale ones)."""
import pytest


@pytest.fixture(scope="session")
def motor_fmu():
    from cemg.fmus.builder import ensure_fmu

    return ensure_fmu("InductionMotor")


@pytest.fixture(scope="session")
def gear_fmu():
    from cemg.fmus.builder import FMU_SOURCE_DIR, ensure_fmu

    if not (FMU_SOURCE_DIR / "GearPair" / "model.c").is_file():
        pytest.skip("the GearPair FMU sources are not there yet")
    return ensure_fmu("GearPair")
