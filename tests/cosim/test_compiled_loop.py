"""The compiled stepping loop (cosim/stepper.c) against the Python reference loop: the same bits on the
default coupled scenario (Gauss-Seidel and Jacobi), the same failure report and rows on an FMU failure
mid-run, the per-connection affine map applied where values cross, and clear errors on a bad switch or a
broken build."""
from pathlib import Path

import numpy as np
import pytest

from cemg.cosim import cosim_master, stepper
from cemg.cosim.cosim_master import CosimError, run_scenario
from cemg.cosim.results import read_results
from cemg.cosim.scenario import ScenarioError, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "study" / "scenarios"
H = 1e-5


@pytest.fixture(autouse=True)
def _needs_both_fmus(gear_fmu, motor_fmu):
    """The scenarios connect the two project FMUs."""


def default_text(settle="0.002", duration="0.01", algorithm="gauss-seidel") -> str:
    text = (SCENARIOS / "default.toml").read_text()
    for old, new in (("settle_time_s = 1.0", f"settle_time_s = {settle}"), ("duration_s = 4.0", f"duration_s = {duration}"),
                     ('algorithm = "gauss-seidel"', f'algorithm = "{algorithm}"')):
        assert old in text
        text = text.replace(old, new)
    return text


def run_both(text, tmp_path, **kw):
    """(python, compiled) results of one scenario text, each run in tmp_path/<loop>/ (scenario s.toml,
    results out.parquet); a CosimError is returned instead of raised."""
    out = []
    for loop in ("python", "compiled"):
        (tmp_path / loop).mkdir()
        sc = parse_scenario(text, source=str(tmp_path / loop / "s.toml"), base_dir=SCENARIOS)
        try:
            out.append(run_scenario(sc, output=tmp_path / loop / "out.parquet", progress=False, loop=loop, **kw))
        except CosimError as exc:
            out.append(exc)
    return out


def assert_same_bits(a, b):
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        assert np.array_equal(a[c].to_numpy(), b[c].to_numpy()), c  # bit for bit (no NaN in a complete run)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_compiled_loop_gives_the_python_loops_bits(tmp_path, algorithm):
    py, c = run_both(default_text(algorithm=algorithm), tmp_path)
    assert len(py) == 1000 and py.attrs["metadata"]["loop"] == "python" and c.attrs["metadata"]["loop"] == "compiled"
    assert_same_bits(py, c)
    assert np.ptp(c["mechanical.y_p"]) > 0 and np.ptp(c["electrical.i_as"]) > 1  # the FMUs really ran
    # communication points t0 + n*h: the time column of the file is the master's own
    np.testing.assert_array_equal(c["time"].to_numpy(), 0.0 + (200 + np.arange(1000)) * H)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_compiled_loop_reports_a_failure_mid_run_as_the_python_loop(tmp_path, algorithm):
    # with 5 uH leakage inductances the motor's RK4 at 10 us diverges after some hundred steps, until the
    # gear pair refuses the torque it is given (fmi2SetReal out of range)
    text = default_text(duration="0.02", algorithm=algorithm).replace(
        "parameters = { V_ll = 400.0", "parameters = { L_ls = 5e-6, L_lr = 5e-6, V_ll = 400.0")
    py, c = run_both(text, tmp_path)
    assert isinstance(py, CosimError) and isinstance(c, CosimError)
    # the same FMU, function, status, time, step and FMU message; only the folders differ
    assert str(py).replace(str(tmp_path / "python"), "X") == str(c).replace(str(tmp_path / "compiled"), "X")
    for words in ("FMU 'mechanical'", "fmi2Error from fmi2SetReal at t = ", "(step ", "out of range"):
        assert words in str(c), (words, str(c))
    (dp, mp), (dc, mc) = read_results(py.results_path), read_results(c.results_path)
    assert mp["status"] == mc["status"] == "failed" and 0 < mc["rows"] == mp["rows"] < 2000
    assert mc["stopped_at_s"] == mp["stopped_at_s"]
    assert_same_bits(dp, dc)


def test_affine_map_of_a_connection_reaches_the_target_in_both_loops(tmp_path, monkeypatch):
    """A per-connection map target = factor*source + offset (identity unless the plan says otherwise) is
    applied where the value crosses: the motor integrates the speed it receives, held over the step, so
    its angle shows 0.5*w_gear + 2 rad/s (Gauss-Seidel: the gear's speed at the end of the step)."""
    factor, offset = 0.5, 2.0
    make_plan = cosim_master._make_plan

    def plan_with_map(*args, **kw):
        plan = make_plan(*args, **kw)
        (link,) = plan.sets["mechanical"]  # mechanical.w_m -> electrical.w_m
        link.affine = (np.full(link.n, factor), np.full(link.n, offset), np.empty(link.n))
        return plan

    monkeypatch.setattr(cosim_master, "_make_plan", plan_with_map)
    text = default_text(settle="0.0", duration="0.005").replace('"electrical.i_cs",', '"electrical.i_cs", "electrical.theta_m",')
    text = text.replace('seed = 0', 'seed = 0\ncoupling = "zoh"')  # the received speed held over the step, as stated
    py, c = run_both(text, tmp_path)
    assert_same_bits(py, c)
    w_received = np.diff(c["electrical.theta_m"].to_numpy()) / H   # speed the motor used in step n -> n+1
    w_gear = c["mechanical.w_m"].to_numpy()
    np.testing.assert_allclose(w_received[1:], factor * w_gear[2:] + offset, rtol=1e-7)
    assert abs(w_received[5] - w_gear[6]) > 10  # the map made a difference


def test_unknown_loop_is_a_clear_error(tmp_path):
    text = default_text().replace('algorithm = "gauss-seidel"', 'algorithm = "gauss-seidel"\nloop = "numba"')
    with pytest.raises(ScenarioError, match=r"x\.toml: \[simulation\.loop\] = 'numba'; allowed: \['compiled', 'python'\]"):
        parse_scenario(text, source="x.toml")
    with pytest.raises(ValueError, match="loop = 'C'; allowed"):
        run_scenario(parse_scenario(default_text(), source="x.toml", base_dir=SCENARIOS), write=False,
                     progress=False, loop="C")


def test_broken_stepper_source_gives_the_compilers_message(tmp_path, monkeypatch):
    broken = tmp_path / "stepper.c"
    broken.write_text(stepper.SOURCE.read_text().replace("int cemg_run_steps(", "int cemg_run_steps(undeclared_t x, "))
    monkeypatch.setattr(stepper, "SOURCE", broken)
    monkeypatch.setenv("CEMG_CACHE_DIR", str(tmp_path / "cache"))
    with pytest.raises(stepper.StepperBuildError) as info:
        stepper.build()
    assert str(broken) in str(info.value) and "undeclared_t" in str(info.value)
    assert not any((tmp_path / "cache").rglob("cemg_stepper-*"))  # nothing half-built left in the cache


def test_an_edited_stepper_source_is_never_served_from_a_stale_build(tmp_path, monkeypatch):
    """The cached library is named by the hash of its source (and headers and flags): an edited or upgraded
    stepper.c gets a new build instead of an old library from the cache."""
    edited = tmp_path / "stepper.c"
    edited.write_text(stepper.SOURCE.read_text() + "\n/* edited */\n")
    before = stepper.library_path()
    monkeypatch.setattr(stepper, "SOURCE", edited)
    after = stepper.library_path()
    assert after != before and after.parent == before.parent and stepper.source_hash() in after.name


def fmi3_text(py3, settle="0.01", duration="0.02", parameters=""):
    """The project's GearPair driven by pythonfmu3's FMI 3.0 motor (tests/fmus/py_motor3.py)."""
    return f"""
[simulation]
step_s = 1e-5
settle_time_s = {settle}
duration_s = {duration}
order = ["mechanical", "motor"]
[fmus.mechanical]
fmu = "GearPair"
parameters = {{ T_L = 2.825, w_m0 = 100.0 }}
[fmus.motor]
fmu = "{py3}"
parameters = {{ {parameters} }}
[connections]
"mechanical.T_e" = "motor.tau"
"motor.omega" = "mechanical.w_m"
[log]
variables = ["mechanical.w_m", "mechanical.y_p", "motor.tau"]
"""


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_compiled_loop_steps_an_fmi3_fmu_with_the_python_loops_bits(tmp_path, foreign_fmus, algorithm):
    """fmi3DoStep with its out-arguments and fmi3Get/SetFloat64 with nValues, called from C: the same bits as
    the Python loop, and the compiled loop is really used (no fallback)."""
    text = fmi3_text(foreign_fmus["py3"]).replace("step_s = 1e-5", f'step_s = 1e-5\nalgorithm = "{algorithm}"')
    py, c = run_both(text, tmp_path)
    assert py.attrs["metadata"]["loop"] == "python" and c.attrs["metadata"]["loop"] == "compiled"
    assert c.attrs["metadata"]["fmus"]["motor"]["fmi_version"] == "3.0"
    assert_same_bits(py, c)
    assert np.ptp(c["motor.tau"]) > 0 and np.ptp(c["mechanical.y_p"]) > 0


def test_compiled_loop_ends_on_an_fmi3_terminate_request_as_the_python_loop(tmp_path, foreign_fmus):
    """terminateSimulation from fmi3DoStep (the motor asks once the speed passes omega_max) ends both loops
    at the same communication point with the same notice (status terminated), and the same rows are kept."""
    py, c = run_both(fmi3_text(foreign_fmus["py3"], settle="0.0", duration="0.01", parameters="omega_max = 120.0"),
                     tmp_path)
    mp, mc = py.attrs["metadata"], c.attrs["metadata"]
    assert mp["status"] == mc["status"] == "terminated" and mp["notice"] == mc["notice"]
    assert "FMU 'motor'" in mc["notice"] and "fmi3DoStep returned terminateSimulation" in mc["notice"]
    assert mp["rows"] == mc["rows"] == len(c) and 10 < mc["rows"] < 1000
    assert_same_bits(py, c)
    assert_same_bits(read_results(py.attrs["results_path"])[0], read_results(c.attrs["results_path"])[0])
