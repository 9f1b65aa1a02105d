"""A shipped scenario with its windows, logged variables or mechanical parameters changed: the helper of the
coupled-run tests of several layers (tests/cosim/test_coupled.py, tests/fmu/test_kinks.py, test_faults.py)."""
from __future__ import annotations

import tomllib
from pathlib import Path

import tomli_w

from cemg.cosim.scenario import parse_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "study" / "scenarios"


def scenario(name: str, settle: float | None = None, duration: float | None = None, extra_log=(),
             coupling: str | None = None, **mech):
    """A shipped scenario with the windows, the logged variables, the coupling (``"zoh"``, ``"extrapolate"``) or
    mechanical parameters changed."""
    doc = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    if coupling is not None:
        doc["simulation"]["coupling"] = coupling
    if settle is not None:
        doc["simulation"]["settle_time_s"] = settle
    if duration is not None:
        doc["simulation"]["duration_s"] = duration
    doc["fmus"]["mechanical"].setdefault("parameters", {}).update(mech)
    doc["log"]["variables"] += [v for v in extra_log if v not in doc["log"]["variables"]]
    return parse_scenario(tomli_w.dumps(doc), source=f"{name} (test)", base_dir=SCENARIOS)
