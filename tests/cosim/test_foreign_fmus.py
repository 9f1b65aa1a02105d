"""Other people's FMUs swapped in through a scenario, with no hand-editing of their XML: a pythonfmu motor
(FMI 2.0, its own names, no units), the same motor from pythonfmu3 (FMI 3.0) and a C FMU written in the
manner of the Reference-FMUs (speed in rpm, torque in N.mm, strict about when a variable may be set).

Each drives the project's GearPair; at steady state the motor's mean torque must equal the gear's demand,
which the gear reports through its own energy outputs (the work done on the load and every loss, plus
the change of stored energy, over the angle the rotor turned), within 1 %."""
import logging
import math

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import ScenarioError

ENERGY = ["E_load", "E_bearing", "E_mesh_damp", "E_shaft_damp", "E_visc", "E_fric", "E_kin", "E_pot"]
RPM = 2 * math.pi / 60  # rad/s per rpm (definition of the revolution per minute)


@pytest.fixture(autouse=True)
def _needs_gear(gear_fmu):
    """The motors drive the project's GearPair."""


def scenario(fmu, torque, speed, connection=None, settle=0.1, duration=0.1, log=(), coupling=None):
    """GearPair driven by ``fmu``'s output ``torque``, which gets the gear's speed on its input ``speed``;
    ``connection``: the TOML value of the torque connection (default ``"motor.<torque>"``); ``coupling``: the
    [simulation] coupling (default: the master's)."""
    logged = [f"mechanical.{v}" for v in ENERGY + ["W_param", "theta_m", "w_m"]] + [f"motor.{torque}", *log]
    connection = connection or f'"motor.{torque}"'
    return f"""
[simulation]
step_s = 1e-5{"" if coupling is None else chr(10) + f'coupling = "{coupling}"'}
settle_time_s = {settle}
duration_s = {duration}
order = ["mechanical", "motor"]
[fmus.mechanical]
fmu = "GearPair"
parameters = {{ T_L = 2.825, w_m0 = 156.75 }}
[fmus.motor]
fmu = "{fmu}"
[connections]
"mechanical.T_e" = {connection}
"motor.{speed}" = "mechanical.w_m"
[log]
variables = {logged!r}
""".replace("'", '"')


def run(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return run_scenario(path, output=tmp_path / f"{name}.parquet", progress=False)


def gear_demand_N_m(df) -> float:
    """Mean torque the gear pair takes from the motor shaft: (work on the load + losses + change of stored
    energy - work of the varying mesh stiffness) / angle turned (the GearPair's energy balance)."""
    work = sum(df[f"mechanical.{e}"].iloc[-1] - df[f"mechanical.{e}"].iloc[0] for e in ENERGY)
    work -= df["mechanical.W_param"].iloc[-1] - df["mechanical.W_param"].iloc[0]
    return work / (df["mechanical.theta_m"].iloc[-1] - df["mechanical.theta_m"].iloc[0])


def mean_torque(df, column, factor=1.0):
    """Time mean of the motor's torque over the logged window, weighted by speed as the work is."""
    w = df["mechanical.w_m"].to_numpy()
    return factor * float(np.sum(df[column].to_numpy()[1:] * w[1:]) / np.sum(w[1:]))


def test_pythonfmu_motor_without_units_drives_the_gear_pair(tmp_path, foreign_fmus, caplog):
    text = scenario(foreign_fmus["py"], "tau", "omega")
    with caplog.at_level(logging.WARNING, logger="cemg.cosim"):
        df = run(tmp_path, text)
    meta = df.attrs["metadata"]
    # unitless <-> unit-bearing connections pass unchanged, with a warning in the log and the metadata
    assert len(meta["warnings"]) == 2 and all("no unit" in w for w in meta["warnings"])
    assert sum("no unit" in r.getMessage() for r in caplog.records) == 2
    assert meta["connection_units"]["mechanical.T_e"]["factor"] == 1.0
    demand = gear_demand_N_m(df)
    assert demand > 2.825 * 19 / 48  # at least the load torque reflected to the motor shaft
    print(f"pythonfmu motor: mean torque {mean_torque(df, 'motor.tau'):.6f} N.m, gear demand {demand:.6f} N.m")
    assert mean_torque(df, "motor.tau") == pytest.approx(demand, rel=0.01)


def test_fmi3_motor_runs_coupled_and_agrees_with_its_fmi2_twin(tmp_path, foreign_fmus):
    """pythonfmu3's FMI 3.0 motor computes the same arithmetic as the pythonfmu one: the coupled runs agree
    bit for bit, so the FMI 3.0 path steps, sets and gets exactly as the FMI 2.0 one."""
    df2 = run(tmp_path, scenario(foreign_fmus["py"], "tau", "omega", settle=0.02, duration=0.05), "fmi2.toml")
    df3 = run(tmp_path, scenario(foreign_fmus["py3"], "tau", "omega", settle=0.02, duration=0.05), "fmi3.toml")
    assert df3.attrs["metadata"]["fmus"]["motor"]["fmi_version"] == "3.0"
    for column in df2.columns:
        np.testing.assert_array_equal(df3[column].to_numpy(), df2[column].to_numpy(), err_msg=column)
    assert np.ptp(df3["motor.tau"]) > 0  # the motor responds to the gear's speed ripple


def test_fmi3_terminate_request_ends_the_run_and_keeps_the_rows(tmp_path, foreign_fmus, caplog):
    """The FMI 3.0 motor asks to terminate once the gear, started at 100 rad/s, passes omega_max = 120 rad/s:
    the run ends at that communication point (FMI 3.0 section 4.2.1, as FMPy ends it), status ``terminated``,
    the rows kept, and one notice naming the FMU and the time."""
    from cemg.cosim.results import read_results

    # zoh: the motor holds the speed as received, so it asks in the step after the logged speed passed 120
    text = scenario(foreign_fmus["py3"], "tau", "omega", settle=0.0, duration=0.01, coupling="zoh").replace(
        "w_m0 = 156.75", "w_m0 = 100.0").replace('fmu = "' + str(foreign_fmus["py3"]) + '"',
                                                  'fmu = "' + str(foreign_fmus["py3"]) + '"\nparameters = { omega_max = 120.0 }')
    with caplog.at_level(logging.WARNING, logger="cemg.cosim"):
        df = run(tmp_path, text)
    notice = next(r.getMessage() for r in caplog.records if "ended the simulation" in r.getMessage())
    for w in ("FMU 'motor'", "terminateSimulation", "fmi3DoStep", "the last row is at t = "):
        assert w in notice, f"{w!r} not in {notice!r}"
    data, meta = read_results(df.attrs["results_path"])
    assert meta["status"] == "terminated" and meta["error"] is None and 10 < len(data) < 1000
    assert meta["stopped_at_s"] == data["time"].iloc[-1] and f"t = {meta['stopped_at_s']:.9g} s" in notice
    w = data["mechanical.w_m"].to_numpy()
    # the motor sees the speed of the previous point: it asks in the step after the logged speed passed 120
    assert w[0] == pytest.approx(100.0, abs=1e-6) and w[-2] <= 120.0 < w[-1] + 1.0 and (w[:-2] <= 120.0).all()


def test_c_motor_in_rpm_and_N_mm_is_converted_on_its_connections(tmp_path, foreign_fmus):
    # zoh: the motor's logged input is then exactly the gear's speed it received, converted
    df = run(tmp_path, scenario(foreign_fmus["rpm"], "torque", "speed", log=("motor.speed",), coupling="zoh"))
    meta = df.attrs["metadata"]
    assert meta["warnings"] == []
    speed, torque = meta["connection_units"]["motor.speed"], meta["connection_units"]["mechanical.T_e"]
    assert (speed["source_unit"], speed["target_unit"]) == ("rad/s", "rpm")
    assert speed["factor"] == pytest.approx(1 / RPM, rel=1e-15) and speed["offset"] == 0.0
    assert torque["factor"] == pytest.approx(1e-3, rel=1e-15)
    # the speed the motor received is the gear's speed in rpm, at every communication point
    np.testing.assert_allclose(df["motor.speed"], df["mechanical.w_m"] / RPM, rtol=1e-14)
    assert 0.99 * 1500 < df["motor.speed"].mean() < 1500  # a small slip below the synchronous 1500 rpm
    print(f"RpmMotor: mean torque {mean_torque(df, 'motor.torque', 1e-3):.6f} N.m, gear demand "
          f"{gear_demand_N_m(df):.6f} N.m, mean speed {df['motor.speed'].mean():.4f} rpm")
    assert mean_torque(df, "motor.torque", 1e-3) == pytest.approx(gear_demand_N_m(df), rel=0.01)


def test_jacobi_converts_on_the_values_of_the_previous_communication_point(tmp_path, foreign_fmus):
    """Jacobi: every FMU steps, then all values are exchanged, so the speed the motor holds at a point is the
    gear's speed of the point before, in rpm."""
    text = scenario(foreign_fmus["rpm"], "torque", "speed", settle=0.0, duration=0.005, log=("motor.speed",),
                    coupling="zoh")  # the held value of the point before (extrapolating, a weighted sum of them)
    df = run(tmp_path, text.replace("step_s = 1e-5", 'step_s = 1e-5\nalgorithm = "jacobi"'))
    speed, w = df["motor.speed"].to_numpy(), df["mechanical.w_m"].to_numpy()
    np.testing.assert_allclose(speed[1:], w[:-1] / RPM, rtol=1e-14)
    assert np.ptp(w) > 0


def test_a_declared_factor_overrides_the_units(tmp_path, foreign_fmus):
    """factor/offset in the scenario replace the unit conversion; the same map gives the same run."""
    kw = dict(settle=0.02, duration=0.01, log=("motor.speed",))
    by_units = run(tmp_path, scenario(foreign_fmus["rpm"], "torque", "speed", **kw), "a.toml")
    text = scenario(foreign_fmus["rpm"], "torque", "speed", '{ source = "motor.torque", factor = 0.001 }', **kw)
    by_factor = run(tmp_path, text, "b.toml")
    np.testing.assert_array_equal(by_factor["mechanical.w_m"], by_units["mechanical.w_m"])
    assert by_factor.attrs["metadata"]["warnings"] and "replace" in by_factor.attrs["metadata"]["warnings"][0]
    # a factor wrong by the N.mm/N.m ratio makes the motor 1000x stiffer: its slip shrinks 1000x
    wrong = run(tmp_path, text.replace("factor = 0.001", "factor = 1.0"), "c.toml")
    slip, wrong_slip = 1500 - by_units["motor.speed"].mean(), 1500 - wrong["motor.speed"].mean()
    assert 0 < wrong_slip < slip / 100


def test_a_unit_override_declares_what_a_unitless_output_delivers(tmp_path, foreign_fmus):
    """``unit = "N.m"`` on the pythonfmu motor's torque: that connection is no longer unitless (no warning,
    the unit recorded), the other one still warns; N.m into N.m leaves the run unchanged."""
    kw = dict(settle=0.0, duration=0.01)
    plain = run(tmp_path, scenario(foreign_fmus["py"], "tau", "omega", **kw), "plain.toml")
    text = scenario(foreign_fmus["py"], "tau", "omega", '{ source = "motor.tau", unit = "N.m" }', **kw)
    declared = run(tmp_path, text, "declared.toml")
    meta = declared.attrs["metadata"]
    assert meta["connection_units"]["mechanical.T_e"]["source_unit"] == "N.m"
    assert len(meta["warnings"]) == 1 and "motor.omega" in meta["warnings"][0]
    for column in plain.columns:
        np.testing.assert_array_equal(declared[column].to_numpy(), plain[column].to_numpy(), err_msg=column)


def test_a_unit_override_replacing_a_declared_unit_converts_and_warns(tmp_path, foreign_fmus):
    """RpmMotor declares its torque in N.mm; a scenario saying it is really N.m drops the 1e-3 and says so."""
    text = scenario(foreign_fmus["rpm"], "torque", "speed", '{ source = "motor.torque", unit = "N.m" }',
                    settle=0.0, duration=0.001)
    meta = run(tmp_path, text).attrs["metadata"]
    assert meta["connection_units"]["mechanical.T_e"]["factor"] == 1.0
    assert meta["warnings"] == ["motor.torque: the scenario's unit [N.m] replaces the FMU's declared [N.mm]"]


def test_start_values_are_set_in_the_phase_fmi_allows(tmp_path, foreign_fmus):
    """RpmMotor refuses a value set in a phase FMI 2.0 forbids: ``torque`` (initial = approx) only before
    initialization mode, parameters before or in it. The master's run equals fmpy's ``simulate_fmu``
    (an independent master) with the same start values and constant input."""
    from fmpy import simulate_fmu

    starts = {"torque": 1500.0, "n_sync": 1000.0, "slope": 400.0, "T_lag": 0.005}
    text = f"""
[simulation]
step_s = 1e-4
duration_s = 0.02
[fmus.motor]
fmu = "{foreign_fmus['rpm']}"
parameters = {{ n_sync = 1000.0, slope = 400.0, T_lag = 0.005 }}
inputs = {{ speed = 990.0 }}
start = {{ torque = 1500.0 }}
[log]
variables = ["motor.torque"]
"""
    df = run(tmp_path, text)
    ref = simulate_fmu(str(foreign_fmus["rpm"]), start_time=0.0, stop_time=0.02, step_size=1e-4, output_interval=1e-4,
                       start_values={**starts, "speed": 990.0}, output=["torque"])
    torque = df["motor.torque"].to_numpy()
    assert torque[0] == 1500.0  # the approx start value reached the FMU before initialization mode
    assert torque[1] == pytest.approx(4000.0 + (1500.0 - 4000.0) * math.exp(-1e-4 / 0.005), rel=1e-14)
    np.testing.assert_allclose(torque, ref["torque"][:len(torque)], rtol=1e-12)


@pytest.mark.parametrize("key,value,words", [
    ("start", "{ torque_ss = 1.0 }", ["[fmus.motor]", "torque_ss", "cannot be set", "calculated"]),
    ("start", "{ n_sync = 1.0 }", ["[fmus.motor.start]", "n_sync", "parameter"]),
    ("inputs", "{ }", ["[fmus.motor.inputs]", "motor.speed", "neither connected", 'speed = "start"']),
])
def test_values_fmi_does_not_allow_to_set_and_missing_inputs_are_refused(tmp_path, foreign_fmus, key, value, words):
    given = "" if key == "inputs" else "inputs = { speed = 10.0 }"
    text = f"""
[simulation]
step_s = 1e-4
duration_s = 0.001
[fmus.motor]
fmu = "{foreign_fmus['rpm']}"
{given}
{key} = {value}
[log]
variables = ["motor.torque"]
"""
    with pytest.raises(ScenarioError) as info:
        run(tmp_path, text)
    for w in words:
        assert w in str(info.value), f"{w!r} not in {info.value}"


def test_input_left_at_its_start_value_on_request(tmp_path, foreign_fmus):
    text = f"""
[simulation]
step_s = 1e-4
duration_s = 0.001
[fmus.motor]
fmu = "{foreign_fmus['rpm']}"
inputs = {{ speed = "start" }}
[log]
variables = ["motor.speed", "motor.torque"]
"""
    df = run(tmp_path, text)
    assert (df["motor.speed"] == 0.0).all() and df["motor.torque"].iloc[-1] > 0  # standstill torque builds up


def test_an_fmu_that_refuses_to_instantiate_is_named(tmp_path, foreign_fmus):
    """RpmMotor refuses a GUID other than its own (as FMI 2.0 2.1.5 asks): an archive whose XML carries
    another GUID fails in fmi2Instantiate, with a clear error, not a traceback from fmpy."""
    import zipfile

    from cemg.cosim.cosim_master import CosimError

    bad = tmp_path / "RpmMotor_other_guid.fmu"
    with zipfile.ZipFile(foreign_fmus["rpm"]) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"{3f1c9a62-0b7e-4d8a-9e35-6c2d4b1a7f08}", b"{00000000-0000-0000-0000-000000000000}")
            dst.writestr(item, data)
    text = f"""
[simulation]
step_s = 1e-4
duration_s = 0.001
[fmus.motor]
fmu = "{bad}"
inputs = {{ speed = "start" }}
[log]
variables = ["motor.torque"]
"""
    with pytest.raises(CosimError) as info:
        run(tmp_path, text)
    assert "FMU 'motor'" in str(info.value) and "fmi2Instantiate failed" in str(info.value)
