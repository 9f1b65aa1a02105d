"""Sweeps over several grids (``[[grid]]``), the condition knobs of a Case (supply template, commanded speed,
friction) and the fault label every case carries: what the map over fault types groups its cells by."""
import math

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario
from cemg.study.cache import ArtefactCache
from cemg.study.case import Case, CaseError
from cemg.study.sweep import _supply_freq, iter_points, plan_tasks
from cemg.study.sweep_spec import SweepSpecError, parse_spec

CHANNELS = {"vibration": "mechanical.y_p", "current": "electrical.i_as"}


def doc_of(grid, noise=None) -> dict:
    return {"sweep": {"scenario": "dol"}, "simulation": {"duration_s": 0.5, "settle_time_s": 0.2}, "grid": grid,
            "noise": noise or {"snr_db": [10, "inf"], "seeds": 2},
            "analysis": {"channels": dict(CHANNELS), "methods": True, "chain": False, "record_lengths_s": [0.5]}}


def test_grids_are_joined_in_order_and_a_shared_point_runs_once(tmp_path, gear_fmu, motor_fmu):
    """Two grids that both hold the healthy 25 lb case: 2 + 3 - 1 runs, in the grids' order; the second
    grid's own run length, record lengths and SNRs reach its points' tasks and no other point's."""
    spec = parse_spec(doc_of([{"crack_percent": [0, 60]},
                              {"crack_percent": [0]},
                              {"missing_tooth": [True], "duration_s": 1.0, "record_lengths_s": [0.5, 1.0],
                               "snr_db": {"vibration": [0], "current": [40, 60]}}]), "g.toml")
    points = list(iter_points(spec, ArtefactCache(tmp_path)))
    assert [p.name for p in points] == ["crack00_25lb_dol", "crack60_25lb_dol", "crack00_missing_25lb_dol_1s"]
    assert [p.index for p in points] == [0, 1, 2]
    assert spec.n_points == 4   # an upper bound: the repeated point is counted, and run once
    tasks = plan_tasks(spec, points)
    by_point = {p.name: [t for t in tasks if t.point is p] for p in points}
    # SNR 10 (2 seeds) and inf (1) per channel
    assert len(by_point["crack00_25lb_dol"]) == 2 * 3
    missing = by_point["crack00_missing_25lb_dol_1s"]
    assert sorted((t.channel, t.snr_db) for t in missing) == \
        sorted([("vibration", 0.0)] * 2 + [("current", 40.0)] * 2 + [("current", 60.0)] * 2)
    assert {tuple(t.inputs["record_lengths_s"]) for t in missing} == {(0.5, 1.0)}
    assert "duration_s = 1.0" in points[2].text and "duration_s = 0.5" in points[0].text


def test_every_case_states_its_fault_and_condition(tmp_path, gear_fmu, motor_fmu):
    """The labels the map groups by, stated even where the case leaves a value to its template."""
    spec = parse_spec(doc_of([{"crack_percent": [0, 60], "crack_path": ["lefm"]},
                              {"template": ["foc_drive"], "pinion_runout_um": [20.0], "friction_mu": [0.12]},
                              {"speed_Hz": [10.0], "spall_depth_um": [20.0], "spall_length_mm": [1.0]}]), "g.toml")
    labels = {p.name: p.labels for p in iter_points(spec, ArtefactCache(tmp_path))}
    got = {name: (lab["fault_type"], lab["fault_size"], lab["fault_size_unit"], lab["supply"], lab["speed_Hz"],
                  lab["friction_mu"]) for name, lab in labels.items()}
    assert got == {
        "crack00_25lb_dol": ("healthy", 0.0, "", "dol", 25.0, 0.06),
        "crack60_lefm_25lb_dol": ("crack_lefm", 60.0, "%", "dol", 25.0, 0.06),
        # the FOC template holds 156.71 rad/s (its own w_ref): that is its commanded speed
        "crack00_25lb_rop20_mu0p12_foc_drive": ("pinion_runout", 20.0, "um", "foc_drive",
                                               round(156.71 / (2 * math.pi), 6), 0.12),
        "crack00_sp20_L1_at0_25lb_n10Hz_dol": ("spall", 20.0, "um", "dol", 10.0, 0.06),
    }


def test_the_speed_knob_sets_the_drive_or_the_grid_on_its_v_f_line():
    """speed_Hz on a drive: its speed reference and hold frequency; on the grid: its frequency, the voltage
    on the V/f line of the template's 400 V at 50 Hz up to 400 V (constant flux, then constant voltage)."""
    def fmus(case):
        return case.scenario_doc()["fmus"]

    foc = fmus(Case(template="foc_drive", speed_Hz=40.0))
    assert foc["drive"]["inputs"]["w_ref"] == pytest.approx(2 * math.pi * 40.0)
    assert foc["drive"]["parameters"]["f_hold"] == foc["electrical"]["parameters"]["f_s"] == 80.0
    for speed, volts in ((10.0, 160.0), (25.0, 400.0), (50.0, 400.0)):
        motor = fmus(Case(template="dol", speed_Hz=speed))["electrical"]["parameters"]
        assert (motor["f_s"], motor["V_ll"]) == (pytest.approx(2 * speed), pytest.approx(volts))
    assert fmus(Case(template="dol", friction_mu=0.0))["mechanical"]["parameters"]["mu"] == 0.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(speed_Hz=25.0, f_s_Hz=50.0), "speed_Hz = 25 with f_s_Hz = 50: both set the supply frequency"),
    (dict(speed_Hz=-1.0), "speed_Hz = -1.0 must be a positive number"),
    (dict(friction_mu=1.5), r"friction_mu = 1.5 must be a number in \[0, 1\]"),
    (dict(friction_mu=True), r"friction_mu = True must be a number in \[0, 1\]"),
])
def test_a_bad_condition_knob_is_one_line(kwargs, match):
    with pytest.raises(CaseError, match=match) as err:
        Case(**kwargs)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("grid, match", [
    ({"crack_percent": [0, 60], "duration_s": 1.0},
     r"g.toml: \[grid\] sets \['duration_s'\]: only a \[\[grid\]\] table of several grids has settings"),
    ([{"crack_percent": [0]}, {"crack_pct": [60]}], r"g.toml: grid\[1\].crack_pct is neither a case axis"),
    ([{"crack_percent": [0]}, {"crack_percent": [60], "duration_s": -1}],
     r"g.toml: grid\[1\].duration_s = -1 must be a positive number of seconds"),
    ([{"crack_percent": [0]}, {"crack_percent": [60], "snr_db": {"current": [10]}}],
     r"g.toml: grid\[1\].snr_db table has the channel\(s\) \['current'\]; it needs one SNR list for each channel"),
    ([{"crack_percent": [0]}, {"crack_percent": [60], "record_lengths_s": [0]}],
     r"g.toml: grid\[1\].record_lengths_s = \[0\] must be a list of distinct positive record lengths"),
    ([{"crack_percent": [20]}, {"missing_tooth": [True]}], r"g.toml: the grid has no healthy point"),
])
def test_a_bad_grid_is_one_line_naming_the_grid(grid, match):
    from cemg.study.sweep_spec import check_map_grid

    with pytest.raises(SweepSpecError, match=match) as err:
        check_map_grid(parse_spec(doc_of(grid), "g.toml"))
    assert "\n" not in str(err.value)


def test_mcsa_of_a_field_oriented_drive_reads_the_lines_around_its_own_frequency(gear_fmu, motor_fmu):
    """At rated load the FOC drive runs its motor at the speed's frequency plus the slip's: the supply
    frequency MCSA uses is the currents' fundamental, equal to the drive's own electrical speed w_e / 2 pi
    (its output, an independent reading) to 1e-3 Hz (the record's frequency resolution is 2 Hz; an 8 s MCSA
    record's 0.125 Hz), and 1 to 3 Hz above the motor's hold frequency."""
    case = Case(template="foc_drive", gear_torque_Nm=60.0)
    sc = case.scenario(duration_s=0.5, settle_time_s=1.0, log=["drive.w_e"])
    df = run_scenario(sc, progress=False, write=False)
    phases = {n: df[f"electrical.{n}"].to_numpy() for n in ("i_as", "i_bs", "i_cs")}
    meta = {"fmus": {"electrical": {"inputs": {}}}, "connections": ["drive.v_as -> electrical.v_as"]}
    f_s = _supply_freq(meta, "electrical.i_as", phases, 1e5)
    f_drive = float(np.mean(df["drive.w_e"].to_numpy())) / (2 * math.pi)
    assert f_s == pytest.approx(f_drive, abs=1e-3)
    assert 1.0 < f_s - 50.0 < 3.0


def test_a_report_change_recomputes_no_analysis():
    """The analysis artefacts' code version is the analysis package and the study modules that compute them
    (the tasks, the record and channel readers), not the reports: fixing a report's text must not throw away
    the map's methods tasks, while a change to the tasks' code must recompute them."""
    from cemg.study.sweep import code_files

    names = {f.name for f in code_files("cemg.study.sweep")}
    assert {"sweep.py", "channels.py"} <= names
    assert not names & {"report_text.py", "fault_map_report.py", "map_report.py", "report.py", "study.py"}
    assert {f.name for f in code_files("cemg.study.dataset")} == {"sweep.py", "channels.py", "dataset.py"}
    assert "pipeline.py" in {f.name for f in code_files("cemg.analysis")}   # a package: every module
