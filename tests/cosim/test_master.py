"""The co-simulation master: clear errors on malformed scenarios, results kept on a mid-run FMU failure,
bit-identical results from identical runs."""
import math

import numpy as np
import pytest

from cemg.cosim.cosim_master import CosimError, run_scenario
from cemg.cosim.results import read_results
from cemg.cosim.scenario import ScenarioError, load_scenario

# b (the motor) drives a (the gear pair); a steps first in Gauss-Seidel order
GOOD = """
[simulation]
step_s = 1e-5
settle_time_s = 0.01
duration_s = 0.02
order = ["a", "b"]
[fmus.a]
fmu = "GearPair"
inputs = { }
[fmus.b]
fmu = "InductionMotor"
[connections]
"a.T_e" = "b.T_e"
"b.w_m" = "a.w_m"
[log]
variables = ["a.y_p", "b.T_e"]
"""


@pytest.fixture(autouse=True)
def _needs_both_fmus(gear_fmu, motor_fmu):
    """The scenarios connect the two project FMUs."""


def write(tmp_path, text, name="scenario.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def run_text(tmp_path, text, **kw):
    return run_scenario(write(tmp_path, text), output=tmp_path / "out.parquet", progress=False, **kw)


# (what is wrong, replace this, by this, words the message must contain)
MALFORMED = [
    ("missing FMU file", 'fmu = "GearPair"', 'fmu = "nowhere/Gear.fmu"', ["[fmus.a.fmu]", "no such file"]),
    ("unknown logged variable", '"a.y_p", "b.T_e"', '"a.y_p", "b.torque"', ["[log]", "no variable 'torque'"]),
    ("connection ends at an output", '"b.w_m" = "a.w_m"', '"b.T_e" = "a.w_m"', ["[connections]", "output"]),
    ("connecting two outputs", '"b.w_m" = "a.w_m"', '"a.w_m" = "b.T_e"', ["[connections]", "output"]),
    ("connection starts at an input", '"b.w_m" = "a.w_m"', '"b.w_m" = "a.T_e"',
     ["[connections]", "must start at an output"]),
    ("FMU connected to itself", '"b.w_m" = "a.w_m"', '"b.w_m" = "b.T_e"', ["[connections]", "itself"]),
    ("unit mismatch between FMUs", '"b.w_m" = "a.w_m"', '"b.w_m" = "a.y_p"', ["[connections]", "units differ", "rad/s"]),
    ("connection to a parameter", '"b.w_m" = "a.w_m"', '"b.R_s" = "a.w_m"', ["[connections]", "parameter"]),
    ("duration not a whole number of steps", "duration_s = 0.02", "duration_s = 0.0200005",
     ["[simulation.duration_s]", "whole number of steps"]),
    ("negative step", "step_s = 1e-5", "step_s = -1e-5", ["[simulation.step_s]", "> 0"]),
    ("unknown algorithm", "step_s = 1e-5", 'step_s = 1e-5\nalgorithm = "runge"',
     ["[simulation.algorithm]", "gauss-seidel", "jacobi"]),
    ("misspelt key", "duration_s = 0.02", "duraton_s = 0.02", ["[simulation]", "duraton_s", "allowed"]),
    ("TOML syntax error", "[log]", "[log", ["not valid TOML"]),
    ("Integer parameter given a Real", "[fmus.b]\nfmu = \"InductionMotor\"",
     "[fmus.b]\nfmu = \"InductionMotor\"\nparameters = { P = 4.5 }", ["[fmus.b.parameters]", "P = 4.5", "Integer"]),
    ("parameter out of declared range", "[fmus.b]\nfmu = \"InductionMotor\"",
     "[fmus.b]\nfmu = \"InductionMotor\"\nparameters = { R_s = -1.0 }", ["[fmus.b.parameters]", "R_s", "range"]),
    ("output given as a parameter", "[fmus.b]\nfmu = \"InductionMotor\"",
     "[fmus.b]\nfmu = \"InductionMotor\"\nparameters = { T_e = 1.0 }", ["[fmus.b.parameters]", "T_e", "output"]),
    ("connected input also given a constant", "[fmus.b]\nfmu = \"InductionMotor\"",
     "[fmus.b]\nfmu = \"InductionMotor\"\ninputs = { w_m = 1.0 }", ["[connections]", "b.w_m", "constant"]),
    ("Gauss-Seidel order misses an FMU", 'order = ["a", "b"]', 'order = ["a"]', ["[simulation.order]", "every FMU"]),
    ("unknown FMU alias", '"a.y_p", "b.T_e"', '"a.y_p", "c.T_e"', ["[log]", "no FMU with alias 'c'"]),
    ("nothing logged", '"a.y_p", "b.T_e"', "", ["[log]", "empty"]),
    ("input left unconnected", '"b.w_m" = "a.w_m"', "", ["[fmus.b.inputs]", "b.w_m", "neither connected", '"start"']),
    ("unit override no FMU defines", '"b.w_m" = "a.w_m"', '"b.w_m" = { source = "a.w_m", unit = "furlong/fortnight" }',
     ["[connections]", "furlong/fortnight", "rad/s"]),
    ("unit override of the wrong dimension", '"b.w_m" = "a.w_m"', '"b.w_m" = { source = "a.w_m", unit = "N.m" }',
     ["[connections]", "a.w_m [N.m]", "b.w_m [rad/s]", "incompatible"]),
    ("zero factor", '"b.w_m" = "a.w_m"', '"b.w_m" = { source = "a.w_m", factor = 0 }', ["[connections]", "factor"]),
    ("unit and factor together", '"b.w_m" = "a.w_m"', '"b.w_m" = { source = "a.w_m", unit = "rad/s", factor = 2 }',
     ["[connections]", "not both"]),
]


@pytest.mark.parametrize("what,old,new,words", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_scenario_gives_one_clear_error(tmp_path, what, old, new, words):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ScenarioError) as info:
        run_scenario(path, output=tmp_path / "out.parquet", progress=False)
    message = str(info.value)
    assert str(path) in message  # names the file
    for w in words:
        assert w in message, f"{w!r} not in {message!r}"
    assert not (tmp_path / "out.parquet").exists()


def test_good_scenario_runs_and_records_metadata(tmp_path):
    df = run_text(tmp_path, GOOD)
    assert len(df) == 2000 and list(df.columns) == ["time", "a.y_p", "b.T_e"]
    assert df["time"].iloc[0] == pytest.approx(0.01) and np.all(np.diff(df["time"]) > 0)
    data, meta = read_results(tmp_path / "out.parquet")
    assert meta["status"] == "complete" and meta["rows"] == 2000
    assert meta["scenario"] == GOOD and meta["seed"] == 0
    assert set(meta["fmus"]) == {"a", "b"} and len(meta["fmus"]["a"]["sha256"]) == 64
    assert meta["columns"]["b.T_e"]["unit"] == "N.m" and meta["columns"]["a.y_p"]["unit"] == "m"
    assert {"fmpy", "numpy", "pandas", "pyarrow", "python"} <= set(meta["versions"])
    np.testing.assert_array_equal(data["b.T_e"].to_numpy(), df["b.T_e"].to_numpy())


def test_fmu_failure_mid_run_keeps_the_rows_logged_so_far(tmp_path):
    # b's windings are so stiff (1e-9 H) that RK4 at 10 us diverges after a few hundred steps
    text = GOOD.replace("[fmus.b]\nfmu = \"InductionMotor\"",
                        "[fmus.b]\nfmu = \"InductionMotor\"\nparameters = { L_ls = 1e-9, L_lr = 1e-9, L_m = 1e-9 }")
    text = text.replace("settle_time_s = 0.01", "settle_time_s = 0.0")
    with pytest.raises(CosimError) as info:
        run_text(tmp_path, text)
    message = str(info.value)
    for w in ("fmi2Error", " at t = ", "rows logged before it"):
        assert w in message, f"{w!r} not in {message!r}"
    # b diverges: either its own state turns non-finite, or its torque drives the gear speed out of the
    # range b accepts as input; either way the FMU that refused says so in its own words
    assert ("FMU 'b'" in message and "non-finite" in message) or "out of range" in message, message
    data, meta = read_results(info.value.results_path)
    assert meta["status"] == "failed" and meta["error"] in message
    assert 0 < len(data) < 2000 and meta["rows"] == len(data)
    assert np.isfinite(data["a.y_p"]).all()
    assert meta["stopped_at_s"] == pytest.approx(data["time"].iloc[-1])


def test_identical_runs_give_bit_identical_files(tmp_path):
    path = write(tmp_path, GOOD)
    files = []
    for k in range(2):
        out = tmp_path / f"run{k}.parquet"
        run_scenario(path, output=out, progress=False)
        files.append(out.read_bytes())
    stamps = [read_results(tmp_path / f"run{k}.parquet")[1]["created"].encode() for k in range(2)]
    assert len(stamps[0]) == len(stamps[1])
    assert files[0].replace(stamps[0], b"T" * len(stamps[0])) == files[1].replace(stamps[1], b"T" * len(stamps[1]))


def test_jacobi_and_gauss_seidel_follow_their_definitions(tmp_path):
    """The motor integrates its speed input held over each step, so its angle reveals which speed it got:
    in Gauss-Seidel order (gear first) the gear's speed at the end of the step, in Jacobi the one at its
    start."""
    text = GOOD.replace('"a.y_p", "b.T_e"', '"a.w_m", "b.theta_m"').replace("settle_time_s = 0.01", "settle_time_s = 0.0")
    h = 1e-5
    for algorithm, lag in (("gauss-seidel", 0), ("jacobi", 1)):
        # zoh: the definitions are of the value as received (extrapolating sets a weighted sum of the last ones)
        df = run_text(tmp_path, text.replace("step_s = 1e-5", f'step_s = 1e-5\nalgorithm = "{algorithm}"\n'
                                                               'coupling = "zoh"'))
        w_in = np.diff(df["b.theta_m"].to_numpy()) / h          # speed the motor used in step n -> n+1
        w_gear = df["a.w_m"].to_numpy()
        np.testing.assert_allclose(w_in[1:], w_gear[2 - lag:len(w_gear) - lag], rtol=1e-7, err_msg=algorithm)


def test_scenario_files_of_the_project_parse():
    from pathlib import Path

    for path in sorted((Path(__file__).resolve().parents[2] / "study" / "scenarios").glob("*.toml")):
        sc = load_scenario(path)
        assert sc.duration_s > 0 and math.isclose(sc.step_s, 1e-5)
