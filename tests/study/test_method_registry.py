"""The registry of diagnosis methods (cemg.analysis.registry): a method registered in this process, and
nowhere else, is computed for the channels of its roles, gets its unit in the tables, is scored in the
direction its record states, and appears in the detectability map and in the text of the map's and the
study's reports; bad records, unregistered names and channels without a role are clear errors."""
import numpy as np
import pandas as pd
import pytest

from cemg.analysis import registry
from cemg.analysis.methods import columns, diagnosis_methods
from cemg.analysis.pipeline import analyse_methods
from cemg.analysis.registry import SIGNAL_UNIT, ChannelRole, DiagnosisMethod, MethodRegistryError

FS, F_P, F_S = 10_000.0, 24.63, 50.0
SOURCE = "ISO 2041:2018, vibration, shock and condition monitoring - vocabulary (peak-to-peak value)"


def _peak_to_peak(r):
    return float(np.ptp(r.x))


def _record(x, **kw):
    return dict(dict(name="peak_to_peak", function=_peak_to_peak, roles={ChannelRole.VIBRATION, "current"},
                     expected_direction=+1, unit=SIGNAL_UNIT, description="peak-to-peak value of the record",
                     source=SOURCE), **kw)


@pytest.fixture
def peak_to_peak():
    """peak_to_peak (a crack raises it) and its mirror image with expected direction -1, registered in this
    test process only."""
    up = registry.register(DiagnosisMethod(**_record(None)))
    down = registry.register(DiagnosisMethod(**_record(None, name="minus_peak_to_peak", expected_direction=-1,
                                                       function=lambda r: -_peak_to_peak(r),
                                                       description="minus the peak-to-peak value")))
    yield up, down
    registry.unregister("peak_to_peak")
    registry.unregister("minus_peak_to_peak")


def _signals(crack: bool, duration_s=2.0):
    """A mesh tone of 19 pinion orders with, for the cracked pinion, an impulse once per revolution (the
    cracked tooth's mesh), and a stator current phase-modulated at the pinion frequency by the crack."""
    t = np.arange(int(duration_s * FS)) / FS
    theta = 2 * np.pi * F_P * t
    impulse = np.exp(-((np.mod(theta, 2 * np.pi) - 2 * np.pi * 9 / 19) / 0.05) ** 2)   # on a crest of the tone
    vib = np.cos(19 * theta) + (0.8 * impulse if crack else 0.0)
    cur = 8.2 * np.cos(2 * np.pi * F_S * t + (1e-2 if crack else 0.0) * np.sin(theta))
    return theta, {"vibration": vib, "current": cur}


@pytest.fixture
def methods_table(peak_to_peak):
    """A methods table as a sweep writes it: 2 crack levels x 2 channels x (noise-free + 4 seeds at 20 dB)."""
    rows = []
    for crack in (0, 60):
        theta, sig = _signals(bool(crack))
        for channel, x in sig.items():
            for snr, seeds in ((None, [0]), (20.0, range(4))):
                for seed in seeds:
                    tab = analyse_methods(x, FS, theta, role=channel, channel=channel, snr_db=snr, seed=seed,
                                          snr_reference="fluctuating", mesh_order=19, points_per_rev=800,
                                          supply_freq_hz=F_S if channel == "current" else None)
                    rows.append(tab.assign(crack_percent=crack, gear_torque_Nm=20.0, seed=seed,
                                           snr_db=np.inf if snr is None else snr))
    return pd.concat(rows, ignore_index=True)


def test_a_registered_method_appears_in_the_map_and_the_reports(methods_table, tmp_path):
    from cemg.study.map_report import write_map_outputs
    from cemg.study.report import methods_auc_table, methods_section
    from cemg.study.table_units import column_unit

    m = methods_table
    assert m["peak_to_peak"].notna().all()   # computed for both roles, with no other file changed
    assert column_unit("peak_to_peak") == "<signal>"
    out = write_map_outputs(m, tmp_path, source="registry test")
    dmap = pd.read_csv(out["map"])
    vib = dmap[(dmap["channel"] == "vibration") & (dmap["method"] == "peak_to_peak")].set_index("snr_db")
    # the impulse raises the peak-to-peak: every cracked record above every healthy one, with and without noise
    assert (vib["auc_60"] == 1.0).all() and set(vib["smallest_detected"]) == {"60 %"}
    # the mirror image, oriented by its own expected direction (-1), scores the very same AUC
    mirror = dmap[(dmap["channel"] == "vibration") & (dmap["method"] == "minus_peak_to_peak")].set_index("snr_db")
    pd.testing.assert_series_equal(mirror["auc_60"], vib["auc_60"])
    report = out["report"].read_text()
    for text in ("peak_to_peak", "peak-to-peak value of the record", SOURCE):
        assert text in report
    auc = methods_auc_table(m.rename(columns={"crack_percent": "crack_percent"}).assign(load="20 N.m"), n_boot=100)
    assert set(auc.loc[auc["feature"] == "minus_peak_to_peak", "direction"]) == {-1}
    assert "peak_to_peak" in "\n".join(methods_section(list(dict.fromkeys(auc["feature"]))))


def test_the_channel_role_decides_the_methods_not_the_variable_name(peak_to_peak):
    theta, sig = _signals(True)
    vib = diagnosis_methods(sig["vibration"], FS, theta, role="vibration", mesh_order=19, points_per_rev=800)
    cur = diagnosis_methods(sig["current"], FS, theta, role=ChannelRole.CURRENT, supply_freq_hz=F_S, mesh_order=19,
                            points_per_rev=800)
    assert list(vib) == columns("vibration") and "mcsa_sideband_db" not in vib and "peak_to_peak" in vib
    assert list(cur) == columns("current") and cur["mcsa_readable"] == 1
    assert vib["peak_to_peak"] == pytest.approx(np.ptp(sig["vibration"]), rel=1e-15)


def test_a_record_without_expected_direction_is_refused():
    fields = _record(None)
    del fields["expected_direction"]
    with pytest.raises(TypeError, match="expected_direction"):
        DiagnosisMethod(**fields)
    for bad in (0, 2, True, None, "+1"):
        with pytest.raises(MethodRegistryError, match=r"'peak_to_peak': expected_direction = .* allowed \+1"):
            DiagnosisMethod(**_record(None, expected_direction=bad))
    with pytest.raises(MethodRegistryError, match=r"roles entry = 'acoustic'; allowed \['vibration', 'current'\]"):
        DiagnosisMethod(**_record(None, roles={"acoustic"}))
    with pytest.raises(MethodRegistryError, match="source = ''"):
        DiagnosisMethod(**_record(None, source=""))


def test_unregistered_names_and_unroled_channels_are_clear_errors(peak_to_peak):
    from cemg.study.detectability import detectability_map
    from cemg.study.report import detection_table

    with pytest.raises(MethodRegistryError, match="no diagnosis method 'peak_to_pk' is registered; registered: "):
        registry.get("peak_to_pk")
    with pytest.raises(MethodRegistryError, match="'peak_to_peak' is already registered"):
        registry.register(DiagnosisMethod(**_record(None)))
    theta, sig = _signals(False, duration_s=0.5)
    with pytest.raises(MethodRegistryError, match="'mcsa_sideband_db' does not apply to a vibration channel"):
        diagnosis_methods(sig["vibration"], FS, theta, role="vibration", mesh_order=19, methods=["mcsa_sideband_db"])
    with pytest.raises(MethodRegistryError, match="role = 'mechanical.y_p'; allowed"):
        diagnosis_methods(sig["vibration"], FS, theta, role="mechanical.y_p", mesh_order=19)
    with pytest.raises(ValueError, match="a current needs supply_freq_hz"):
        diagnosis_methods(sig["current"], FS, theta, role="current", mesh_order=19)
    table = pd.DataFrame(dict(channel="vibration", snr_db=10.0, snr_reference="as_given", load="25lb",
                              crack_percent=[0, 0, 60, 60], peak_to_pk=[1.0, 1.1, 2.0, 2.1]))
    with pytest.raises(MethodRegistryError, match="no expected direction for the feature 'peak_to_pk'"):
        detection_table(table, features_scored=["peak_to_pk"], n_boot=10)
    m = table.assign(channel="mechanical.y_p", crack_percent=table["crack_percent"], gear_torque_Nm=20.0, seed=0,
                     record_s=1.0, snr_as_given_db=10.0, snr_fluctuating_db=10.0)
    with pytest.raises(MethodRegistryError, match="channel = 'mechanical.y_p'; allowed \\['vibration', 'current'\\]"):
        detectability_map(m)


def test_a_methods_sweep_with_channels_named_by_variable_is_refused_before_it_runs():
    """With methods = true a channel's name is its role: a list of variables names none, and the plan says
    so (naming the spec and the key) before any simulation."""
    from types import SimpleNamespace

    from cemg.study.sweep import plan_tasks
    from cemg.study.sweep_spec import parse_spec

    doc = {"sweep": {"scenario": "default"}, "grid": {"crack_percent": [0]},
           "analysis": {"channels": ["mechanical.y_p"], "methods": True, "chain": False}}
    spec = parse_spec(doc, source="list.toml")
    point = SimpleNamespace(values={"crack_percent": 0}, run_key="0" * 64, labels={}, settings={})
    with pytest.raises(MethodRegistryError, match=r"list.toml: analysis.channels .*name = 'mechanical.y_p'; "
                                                  r"allowed \['vibration', 'current'\]"):
        plan_tasks(spec, [point])
    ok = parse_spec({**doc, "analysis": {**doc["analysis"], "channels": {"vibration": "mechanical.y_p"}}},
                    source="roles.toml")
    (task, *_), = [plan_tasks(ok, [point])]
    assert task.inputs["methods"] == registry.names("vibration")   # the registered methods are in the cache key
