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


@pytest.fixture(scope="session")
def foreign_fmus(tmp_path_factory):
    """Other people's FMUs, built once per session: ``rpm`` (C, rpm and N.mm), ``py`` (pythonfmu, FMI 2.0,
    no units), ``py3`` (pythonfmu3, FMI 3.0)."""
    pytest.importorskip("pythonfmu")
    pytest.importorskip("pythonfmu3")
    from fmus.build import build_c_fmu, build_python_fmu

    dest = tmp_path_factory.mktemp("foreign_fmus")
    return {"rpm": build_c_fmu("RpmMotor", dest), "py": build_python_fmu("py_motor.py", dest),
            "py3": build_python_fmu("py_motor3.py", dest, fmi3=True)}
