"""The measurement axis of a sweep: per-channel SNR axes (``[noise] snr_db`` as a table by channel) and the
sensor/DAQ presets (``[noise] presets``), whose methods rows are computed on the record as
:func:`cemg.analysis.sensors.measure` gives it (decimated to the DAQ's rate, the angle at the same instants),
with the chain's own SNR in the rows and the chain's full parameters in the cache key."""
import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from cemg.analysis.noise import snr_both_ways
from cemg.analysis.pipeline import analyse_methods
from cemg.analysis.sensors import LA_55_P, NI_9234, PRESET_CHAINS, measure, preset_chain
from cemg.study.cache import ArtefactCache
from cemg.study.sweep import _phases_of, _record_of, measured_record, noise_seed, plan_points, plan_tasks, run_sweep
from cemg.study.sweep_spec import SweepSpecError, check_size, check_spec, parse_spec

CHANNELS = {"vibration": "mechanical.y_p", "current": "electrical.i_as"}


def doc_of(noise: dict, methods: bool = True, grid=None) -> dict:
    return {"sweep": {"scenario": "default"}, "simulation": {"duration_s": 0.5, "settle_time_s": 0.2},
            "grid": grid or {"electrical.V_ll": [390.0, 400.0]}, "noise": noise,
            "analysis": {"channels": dict(CHANNELS), "methods": methods, "chain": False}}


def test_per_channel_snr_axes_and_presets_plan_one_task_each(tmp_path, gear_fmu, motor_fmu):
    """Per point: the vibration's 3 SNRs (2 noisy x 3 seeds + the baseline), the current's 4 (3 x 3 + 1),
    one preset on the vibration and two on the current (3 seeds each): 7 + 10 + 9 = 26 methods tasks."""
    spec = parse_spec(doc_of({"snr_db": {"vibration": [-10, 0, "inf"], "current": [0, 60, 100, "inf"]},
                              "seeds": 3,
                              "presets": {"vibration": ["PCB352C33_NI9234"],
                                          "current": ["LA55P_NI9234", "LA55P_NI9215"]}}), "m.toml")
    assert spec.snrs_for("vibration") == (-10.0, 0.0, math.inf)
    assert spec.snrs_for("current") == (0.0, 60.0, 100.0, math.inf)
    assert spec.snrs_db == (-10.0, 0.0, 60.0, 100.0, math.inf)   # the union: what the reports label
    assert spec.n_analyses == 2 * 26
    tasks = plan_tasks(spec, plan_points(spec, ArtefactCache(tmp_path)))
    assert len(tasks) == spec.n_analyses
    t = pd.DataFrame([(x.point.index, x.channel, x.snr_db, x.seed, x.measurement) for x in tasks],
                     columns=["point", "channel", "snr", "seed", "measurement"])
    awgn = t[t["measurement"] == "awgn"]
    for ch in CHANNELS:
        assert set(awgn.loc[awgn["channel"] == ch, "snr"]) == set(spec.snrs_for(ch))
    assert (t.groupby(["point", "channel", "measurement"]).size().drop("awgn", level=2) == 3).all()
    assert t["measurement"].nunique() == 4 and t[t["measurement"] != "awgn"]["snr"].isna().all()
    # every task its own artefact, and a preset's task its own noise seed
    assert len({x.inputs["noise_seed"] for x in tasks if x.measurement != "awgn"}) == 2 * 9
    keys = [ArtefactCache(tmp_path).path("methods", "x", __import__("cemg.study.cache", fromlist=["content_key"])
                                         .content_key(x.inputs), ".csv") for x in tasks]
    assert len(set(keys)) == len(tasks)
    # a preset reads what its sensor measures: the accelerometer the gear pair's acceleration
    assert {x.inputs["column"] for x in tasks if x.measurement == "PCB352C33_NI9234"} == {"mechanical.a_yp"}
    assert {x.inputs["column"] for x in tasks if x.measurement.startswith("LA55P")} == {"electrical.i_as"}


def test_a_single_snr_list_still_serves_every_channel():
    spec = parse_spec(doc_of({"snr_db": [-10, "inf"], "seeds": 2}), "m.toml")
    assert spec.channel_snrs_db is None and spec.presets == {}
    assert spec.snrs_for("vibration") == spec.snrs_for("current") == (-10.0, math.inf)
    assert spec.n_analyses == 2 * 2 * (2 + 1)


def test_the_cache_key_holds_the_presets_parameters_not_only_its_name(tmp_path, gear_fmu, motor_fmu, monkeypatch):
    """Changing a preset's sensor (same name) gives its tasks new keys, so no stale artefact is reused."""
    from cemg.analysis import sensors
    from cemg.study.cache import content_key

    spec = parse_spec(doc_of({"snr_db": ["inf"], "presets": {"current": ["LA55P_NI9234"]}},
                             grid={"electrical.V_ll": [400.0]}), "m.toml")
    points = plan_points(spec, ArtefactCache(tmp_path))

    def preset_keys():
        return [content_key(t.inputs) for t in plan_tasks(spec, points) if t.measurement != "awgn"]

    before = preset_keys()
    chain = sensors.PRESET_CHAINS["LA55P_NI9234"]
    noisier = dataclasses.replace(chain, sensor=dataclasses.replace(LA_55_P, noise_density_a_per_rthz=20e-6))
    monkeypatch.setitem(sensors.PRESET_CHAINS, "LA55P_NI9234", noisier)
    after = preset_keys()
    assert len(before) == len(after) == 1 and before != after


@pytest.mark.parametrize("noise, methods, match", [
    ({"snr_db": {"vibration": [0]}}, True, r"m.toml: noise.snr_db table has the channel\(s\) \['vibration'\]; "
                                           r"it needs one SNR list for each channel"),
    ({"snr_db": {"vibration": [0], "current": [0, 300]}}, True, r"noise.snr_db.current value 300"),
    ({"snr_db": {"vibration": [0, 0], "current": [0]}}, True, r"noise.snr_db.vibration = \[0, 0\] repeats"),
    ({"snr_db": {"vibration": [], "current": [0]}}, True, r"noise.snr_db.vibration = \[\] must be a non-empty"),
    ({"presets": {"current": ["LA55P_NI9243"]}}, True,
     r"noise.presets.current has 'LA55P_NI9243', no measurement preset; allowed \['LA55P_NI9215', 'LA55P_NI9234', "
     r"'LA55P_ideal'\]"),
    ({"presets": {"vibration": ["LA55P_NI9234"]}}, True,
     r"noise.presets.vibration has 'LA55P_NI9234', a chain that measures current, but the vibration channel is "
     r"measured as acceleration; allowed \['PCB352C33_NI9215', 'PCB352C33_NI9234', 'PCB352C33_ideal'\]"),
    ({"presets": {"current": ["PCB352C33_NI9234"]}}, True, r"a chain that measures acceleration, but the current "
                                                           r"channel is measured as current"),
    ({"presets": {"torque": ["LA55P_NI9234"]}}, True, r"noise.presets.torque names no channel of analysis.channels"),
    ({"presets": {"current": "LA55P_NI9234"}}, True, r"noise.presets.current = 'LA55P_NI9234' must be a non-empty list"),
    ({"presets": {"current": ["LA55P_NI9234"]}}, False, r"noise.presets needs analysis.methods = true"),
    ({"presets": ["LA55P_NI9234"]}, True, r"noise.presets = \['LA55P_NI9234'\] must be a table"),
    ({"preset": {"current": ["LA55P_NI9234"]}}, True, r"\[noise\] has unknown key\(s\) \['preset'\]"),
])
def test_a_wrong_measurement_axis_is_refused_in_one_line(noise, methods, match):
    doc = doc_of(noise, methods)
    if not methods:
        doc["analysis"]["chain"] = True
    with pytest.raises(SweepSpecError, match=match) as info:
        parse_spec(doc, "m.toml")
    assert "\n" not in str(info.value)


def test_a_spec_changed_in_code_keeps_its_axes_consistent():
    spec = parse_spec(doc_of({"snr_db": {"vibration": [0, "inf"], "current": [0, 100]}}), "m.toml")
    check_spec(spec)
    with pytest.raises(SweepSpecError, match=r"noise.snr_db = \[10.0\] is not the union of the per-channel"):
        check_spec(dataclasses.replace(spec, snrs_db=(10.0,)))
    with pytest.raises(SweepSpecError, match=r"\[dataset\] needs one SNR axis for all its channels"):
        check_spec(dataclasses.replace(spec, dataset={"points_per_rev": 1024}))
    with pytest.raises(SweepSpecError, match=r"noise.presets.current has 'nope', no measurement preset"):
        check_spec(dataclasses.replace(spec, presets={"current": ("nope",)}))


def test_the_size_limit_counts_every_channels_axis_and_presets():
    spec = parse_spec(doc_of({"snr_db": {"vibration": [0], "current": [0, 10, 20]}, "seeds": 100,
                              "presets": {"current": ["LA55P_NI9234"]}}), "m.toml")
    assert spec.n_analyses == 2 * (100 + 300 + 100)
    check_size(spec, max_points=100)
    with pytest.raises(SweepSpecError, match=r"vibration: 1 SNR\(s\) \(1 noisy\), 0 preset\(s\); current: 3 SNR\(s\) "
                                             r"\(3 noisy\), 1 preset\(s\); 100 seed\(s\).* = 1,000 analyses"):
        check_size(spec, max_points=99)


def test_a_preset_that_reads_an_unlogged_variable_is_refused_before_anything_runs(tmp_path, gear_fmu, motor_fmu):
    doc = doc_of({"snr_db": ["inf"], "presets": {"vibration": ["PCB352C33_NI9234"]}},
                 grid={"electrical.V_ll": [400.0]})
    spec = parse_spec(doc, "m.toml")
    point = plan_points(spec, ArtefactCache(tmp_path))[0]
    point.text = point.text.replace('"mechanical.a_yp",', "")
    with pytest.raises(SweepSpecError, match=r"m.toml: noise.presets.vibration = \['PCB352C33_NI9234'\] read "
                                             r"'mechanical.a_yp' .*does not log; add it to its \[log\] variables"):
        plan_tasks(spec, [point])


def test_a_preset_whose_daq_cannot_sample_the_run_is_refused_before_anything_runs(tmp_path, gear_fmu, motor_fmu):
    """The NI 9215 has no anti-alias filter: it can only take every n-th sample of the run, not 100 kHz of a
    run logged at 30 kHz."""
    doc = doc_of({"snr_db": ["inf"], "presets": {"current": ["LA55P_NI9215"]}}, grid={"electrical.V_ll": [400.0]})
    doc["simulation"]["step_s"] = 1 / 30e3
    spec = parse_spec(doc, "m.toml")
    with pytest.raises(SweepSpecError, match=r"m.toml: noise.presets.current = \['LA55P_NI9215'\]: 'LA55P_NI9215' "
                                             r"cannot measure the run's record \(\[simulation\] step_s = 3.33333e-05 s\)"):
        plan_tasks(spec, plan_points(spec, ArtefactCache(tmp_path)))


def test_a_preset_name_is_looked_up_in_one_registry():
    x = np.sin(2 * np.pi * 50 * np.arange(20_000) / 100e3)
    chain = preset_chain("LA55P_NI9234")
    np.testing.assert_array_equal(chain.measure(x, 100e3, seed=3).values, measure(x, 100e3, LA_55_P, NI_9234, seed=3).values)
    assert chain.quantity == "current" and preset_chain("PCB352C33_ideal").quantity == "acceleration"
    assert chain.parameters()["daq"]["anti_alias"]["stopband_attenuation_db"] == 100.0
    with pytest.raises(ValueError, match=r"measurement preset 'LA55P'; allowed \['LA55P_NI9215', 'LA55P_NI9234', "
                                         r"'LA55P_ideal', 'PCB352C33_NI9215', 'PCB352C33_NI9234', 'PCB352C33_ideal'\]"):
        preset_chain("LA55P")


SPEC = """
[sweep]
scenario = "default"
[simulation]
duration_s = 0.5
settle_time_s = 0.2
[grid]
"electrical.V_ll" = [400.0]
[noise]
snr_db = { vibration = [10], current = ["inf"] }
seeds = 1
presets = { current = ["LA55P_NI9234"], vibration = ["PCB352C33_NI9234"] }
[analysis]
channels = { vibration = "mechanical.y_p", current = "electrical.i_as" }
methods = true
chain = false
record_lengths_s = [0.25, 0.5]
"""


@pytest.fixture(scope="module")
def measured_sweep(tmp_path_factory, gear_fmu, motor_fmu):
    d = tmp_path_factory.mktemp("measure")
    (d / "spec.toml").write_text(SPEC)
    res = run_sweep(d / "spec.toml", output_dir=d / "out", workers=1, progress=False, report=False, backend="pool")
    return res, pd.read_parquet(d / "out" / "methods.parquet")


def test_a_preset_row_is_the_methods_of_the_record_measure_gives(measured_sweep):
    """The current preset's row equals analyse_methods on measure(i_as, fs, LA 55-P, NI 9234, seed) (the
    three phases each through its own sensor), at the DAQ's 51.2 kHz with the angle at the same instants,
    no noise added, and the row's SNR both ways is the chain's own on that record."""
    res, m = measured_sweep
    rows = m[m["measurement"] == "LA55P_NI9234"].sort_values("record_s")
    assert len(rows) == 2 and rows["snr_db"].isna().all() and (rows["fs"] == NI_9234.sample_rate_hz).all()
    point, run = res.points[0], {"path": str(res.runs[0])}
    seed = noise_seed(point, "current", math.nan, 0, "LA55P_NI9234")
    assert (rows["noise_seed"] == seed).all()
    inputs = {"column": "electrical.i_as", "analysis": {"angle_channel": "mechanical.theta_p", "mesh_order": None}}
    x, angle, fs, order, meta = _record_of(run, inputs, None)
    rec = measure(x, fs, LA_55_P, NI_9234, seed=seed)
    n = int(round(0.25 * rec.fs_hz))
    # the task's record, from the same run and seed, is measure()'s record
    got = measured_record(x, angle, fs, PRESET_CHAINS["LA55P_NI9234"].parameters(), seed=seed)
    np.testing.assert_array_equal(got["values"], rec.values[:got["values"].size])
    assert got["values"].size >= rec.values.size - 1   # at most the sample past the run's last instant dropped
    t_out = np.arange(got["values"].size) / rec.fs_hz
    np.testing.assert_allclose(got["angle"], np.interp(t_out, np.arange(x.size) / fs, angle), rtol=0, atol=1e-12)
    both = snr_both_ways(rec.reference[:n], rec.values[:n])
    first = rows.iloc[0]
    assert first["n_samples"] == n
    assert first["snr_as_given_db"] == pytest.approx(both["as_given_db"], abs=1e-9)
    assert first["snr_fluctuating_db"] == pytest.approx(both["fluctuating_db"], abs=1e-9)
    assert first["awgn_equivalent_fluctuating_db"] == pytest.approx(both["fluctuating_db"] - rec.rate_offset_db)
    # the whole row: the methods of that record, the other phases each through its own sensor of the chain
    phases, r_s, poles = _phases_of(run["path"], meta, "electrical.i_as")
    full = measured_record(x, angle, fs, PRESET_CHAINS["LA55P_NI9234"].parameters(), seed=seed, phases=phases,
                           x_phase="i_as")
    np.testing.assert_array_equal(full["phases"]["i_as"], got["values"])
    own = measure(phases["i_bs"], fs, LA_55_P, NI_9234, seed=np.random.SeedSequence(seed, spawn_key=(2,)))
    np.testing.assert_array_equal(full["phases"]["i_bs"], own.values[:got["values"].size])
    for row in (first, rows.iloc[1]):
        k = int(row["n_samples"])
        want = analyse_methods(full["values"][:k], rec.fs_hz, full["angle"][:k], role="current", mesh_order=order,
                               supply_freq_hz=float(row["supply_freq_hz"]), channel="current", points_per_rev=4000,
                               phases={n: v[:k] for n, v in full["phases"].items()}, x_phase="i_as", r_s_ohm=r_s,
                               poles=poles).iloc[0]
        features = ["mcsa_sideband_db", "tsa_order_1", "env_order_1", "tsa_kurtosis", "park_modulus_fp",
                    "torque_estimate_fp"]
        np.testing.assert_allclose(row[features].astype(float), want[features].astype(float), rtol=1e-9,
                                   equal_nan=True)
    # the 0.5 s record gives every method but MCSA (its sidebands need a longer record's resolution)
    assert np.isfinite(rows.iloc[1][features[1:]].astype(float)).all()


def test_the_vibration_preset_measures_the_acceleration(measured_sweep):
    res, m = measured_sweep
    rows = m[m["measurement"] == "PCB352C33_NI9234"]
    assert len(rows) == 2 and (rows["signal"] == "mechanical.a_yp").all() and (rows["channel"] == "vibration").all()
    awgn = m[m["measurement"] == "awgn"]
    assert set(awgn.loc[awgn["channel"] == "vibration", "snr_db"]) == {10.0}
    assert set(awgn.loc[awgn["channel"] == "current", "snr_db"]) == {math.inf}
    assert (awgn["awgn_equivalent_as_given_db"] == awgn["snr_as_given_db"]).all() and (m["n_clipped"] == 0).all()
    # the accelerometer's own noise (1.5 ug/sqrt(Hz)) and the 24-bit DAQ leave a finite, high SNR
    assert np.isfinite(rows["snr_fluctuating_db"]).all() and (rows["snr_fluctuating_db"] > 20).all()


def test_a_rerun_reuses_every_preset_artefact_bit_for_bit(measured_sweep, tmp_path):
    res, m = measured_sweep
    again = run_sweep(res.output_dir.parent / "spec.toml", output_dir=res.output_dir, workers=1, progress=False,
                      report=False, backend="pool")
    assert again.counts["methods"]["computed"] == 0
    pd.testing.assert_frame_equal(again.methods, m.reset_index(drop=True), check_dtype=False)
