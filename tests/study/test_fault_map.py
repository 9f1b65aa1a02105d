"""The v2 map over fault types and conditions (cemg.study.fault_map) on synthetic methods tables with the real
registry's method names: it reproduces the v1 crack map cell for cell, scores each fault against the healthy
records of its own cell only, corrects the best of the methods for their number by the exact null, counts the
expected chance detections, and refuses a bad table in one line."""
import functools
from itertools import combinations

import numpy as np
import pandas as pd
import pytest

from cemg.analysis import registry
from cemg.study import fault_map as fm
from cemg.study.detectability import detectability_map

BASE = dict(supply="dol", speed_Hz=25.0, friction_mu=0.06, measurement="awgn")


@functools.cache
def names(channel):
    return registry.names(registry.ChannelRole.of(channel, where="test"))


def synthetic(points, *, snrs=(-10.0, 10.0, np.inf), seeds=6, records=(4.0, 8.0), effect=None, rng=0):
    """Methods rows: ``points`` = [(conditions dict, fault_type, size, unit)], per channel, SNR, seed and record
    length; each method's feature is N(0, 1) noise (none when noise-free) plus ``effect(method, (conditions, fault_type, size, channel), snr)``."""
    r = np.random.default_rng(rng)
    effect = effect or (lambda name, point, snr: 0.0)
    rows = []
    for cond, ftype, size, unit in points:
        for channel in ("vibration", "current"):
            for snr in snrs:
                for seed in range(1 if snr == np.inf else seeds):
                    for T in records:
                        row = dict({**BASE, "gear_torque_Nm": 20.0, **cond}, channel=channel, snr_db=snr, seed=seed,
                                   record_s=T, snr_reference="fluctuating", snr_as_given_db=snr + 3.0,
                                   snr_fluctuating_db=snr, fault_type=ftype, fault_size=size, fault_size_unit=unit,
                                   crack_percent=size if ftype.startswith("crack") else 0.0)
                        noise = np.zeros(len(names(channel))) if snr == np.inf else r.normal(size=len(names(channel)))
                        row.update({name: noise[k] + effect(name, (cond, ftype, size, channel), snr)
                                    for k, name in enumerate(names(channel))})
                        rows.append(row)
    return pd.DataFrame(rows)


def crack_effect(name, point, snr):
    """Stronger with the crack, the SNR and the method (a few methods see nothing)."""
    _, _, size, _ = point
    strength = {"tsa_kurtosis": 0.08, "env_order_1": 0.04, "mcsa_sideband_db": 0.02, "tsa_order_1": -0.05}
    return strength.get(name, 0.0) * size * (1.0 if snr == np.inf else 10 ** (snr / 40))


def test_reproduces_the_crack_map_cell_for_cell():
    points = [(dict(gear_torque_Nm=t), "healthy" if c == 0 else "crack_straight_45deg", float(c), "%")
              for t in (2.825, 20.0) for c in (0, 20, 40, 60)]
    methods = synthetic(points, effect=crack_effect)
    old = detectability_map(methods)
    new = fm.fault_detectability_map(methods)
    new = new[new["method"] != fm.ANY_CORRECTED]
    key = ["channel", "method", "gear_torque_Nm", "record_s", "snr_db"]
    assert len(old) == len(new) and set(new["fault_type"]) == {"crack_straight_45deg"}
    j = old.merge(new, on=key, suffixes=("_old", "_new"), validate="one_to_one")
    assert len(j) == len(old)
    assert j["smallest_crack_percent"].equals(j["smallest_size"]), "smallest detected levels differ"
    assert (j["smallest_detected_old"] == j["smallest_detected_new"]).all()
    for col in ("n_healthy", "chance_rate"):
        assert np.array_equal(j[f"{col}_old"], j[f"{col}_new"]), col
    assert np.array_equal(j["n_cracked"], j["n_faulty"])
    # the AUC at every level, from the long table (single methods), is the v1 map's, bit for bit
    aucs = fm.fault_auc_table(methods)
    for c in (20.0, 40.0, 60.0):
        a = old[old["method"] != "any"].merge(aucs[aucs["fault_size"] == c], on=key, validate="one_to_one")
        assert np.array_equal(a[f"auc_{c:g}"], a["auc"], equal_nan=True), c
    # the synthetic effect is strong enough that the map is not trivially all "none"
    assert j["smallest_size"].notna().sum() > 20 and j["smallest_size"].isna().sum() > 20


def test_each_fault_is_scored_against_the_healthy_records_of_its_own_cell():
    """Under the vf drive every feature sits 5 sd higher, healthy or not: a spall with no effect of its own is
    not detected there (it would be against the direct-on-line healthy records), while a runout that moves
    tsa_kurtosis with its size is detected from its middle size up, in both supplies."""
    vf = dict(supply="vf_drive")
    points = [({}, "healthy", 0.0, "um"), (vf, "healthy", 0.0, "um"), (vf, "spall", 20.0, "um"),
              ({}, "pinion_runout", 5.0, "um"), ({}, "pinion_runout", 25.0, "um"), ({}, "pinion_runout", 50.0, "um"),
              (vf, "pinion_runout", 5.0, "um"), (vf, "pinion_runout", 25.0, "um"), (vf, "pinion_runout", 50.0, "um"),
              ({}, "mixed", 1.0, "um")]

    def effect(name, point, snr):
        cond, ftype, size, _ = point
        shift = 5.0 if cond.get("supply") == "vf_drive" else 0.0
        return shift + (4.0 * (size >= 25) if name == "tsa_kurtosis" and ftype == "pinion_runout" else 0.0)
    fmap = fm.fault_detectability_map(synthetic(points, snrs=(0.0,), seeds=10, records=(8.0,), effect=effect))
    assert set(fmap["fault_type"]) == {"spall", "pinion_runout"}, "healthy and mixed get no map cell"
    spall = fmap[fmap["fault_type"] == "spall"]
    assert spall["smallest_size"].isna().all() and set(spall["supply"]) == {"vf_drive"}
    runout = fmap[(fmap["fault_type"] == "pinion_runout") & (fmap["method"] == "tsa_kurtosis")]
    assert sorted(runout["supply"]) == ["dol", "dol", "vf_drive", "vf_drive"]
    assert (runout["smallest_size"] == 25.0).all() and (runout["smallest_detected"] == "25 um").all()
    assert (runout["n_healthy"] == 10).all() and (runout["n_faulty"] == 10).all()
    best = fmap[(fmap["fault_type"] == "pinion_runout") & fmap["method"].isin([fm.ANY, fm.ANY_CORRECTED])]
    assert (best["smallest_size"] == 25.0).all()


def rate_by_enumeration(n_h, n_c, threshold):
    """P(AUC >= threshold) with no effect, by counting every set of ranks of the faulty records."""
    hits = total = 0
    for ranks in combinations(range(1, n_h + n_c + 1), n_c):
        u = sum(ranks) - n_c * (n_c + 1) // 2
        hits += u >= threshold * n_h * n_c - 1e-9
        total += 1
    return hits / total


@pytest.mark.parametrize("n_methods, n", [(3, 5), (16, 8), (9, 7)])
def test_corrected_threshold_bounds_the_family_by_one_methods_chance(n_methods, n):
    """a_k is attainable, the family's Bonferroni rate at a_k is at most one method's at 0.9, and one AUC step
    lower it is not (checked against a count over all rank sets, not the package's null)."""
    a_k = fm.corrected_threshold(0.9, n_methods, n, n)
    single = rate_by_enumeration(n, n, 0.9)
    assert a_k > 0.9 and round(a_k * n * n) == pytest.approx(a_k * n * n)
    assert n_methods * rate_by_enumeration(n, n, a_k) <= single * (1 + 1e-9)
    assert n_methods * rate_by_enumeration(n, n, a_k - 1 / (n * n)) > single


def test_too_few_records_cannot_be_corrected():
    """2 against 2: even AUC = 1 has chance 1/6, and 9 methods times that exceeds one method's rate at 0.9 (the
    same 1/6): the corrected best of the methods detects nothing, the plain one does."""
    assert np.isnan(fm.corrected_threshold(0.9, 9, 2, 2))
    points = [({}, "healthy", 0.0, "tooth"), ({}, "missing_tooth", 1.0, "tooth")]
    fmap = fm.fault_detectability_map(synthetic(points, snrs=(20.0,), seeds=2, records=(8.0,),
                                                effect=lambda n, p, s: 100.0 * (p[1] == "missing_tooth")))
    rows = fmap[fmap["channel"] == "vibration"].set_index("method")
    assert rows.loc[fm.ANY, "smallest_detected"] == "tooth"
    assert rows.loc[fm.ANY_CORRECTED, "smallest_detected"] == "none"
    assert np.isnan(rows.loc[fm.ANY_CORRECTED, "auc_threshold"])


def test_expected_chance_detections_sum_the_noisy_single_method_tests():
    points = [({}, "healthy", 0.0, "um"), ({}, "spall", 5.0, "um"), ({}, "spall", 50.0, "um")]
    fmap = fm.fault_detectability_map(synthetic(points, snrs=(0.0, 20.0, np.inf), seeds=10, records=(8.0,)))
    n_tests, expected = fm.expected_chance_detections(fmap)
    n_single = len(names("vibration")) + len(names("current"))
    assert n_tests == n_single * 2 * 2          # methods x 2 noisy SNRs x 2 sizes; noise-free not counted
    assert expected == pytest.approx(n_tests * rate_by_enumeration(10, 10, 0.9), rel=1e-9)


def test_preset_cells_with_no_snr_are_their_own_cells():
    """A sensor preset has snr_db NaN: its records form a cell of their own and are not dropped."""
    points = [(dict(measurement=p), f, s, "%") for p in ("awgn", "daq16") for f, s in
              (("healthy", 0.0), ("crack_lefm", 60.0))]
    methods = synthetic(points, snrs=(10.0,), seeds=4, records=(8.0,))
    methods.loc[methods["measurement"] == "daq16", "snr_db"] = np.nan
    fmap = fm.fault_detectability_map(methods)
    assert set(fmap["measurement"]) == {"awgn", "daq16"}
    assert (fmap.loc[fmap["measurement"] == "daq16", "n_healthy"] == 4).all()


def test_bad_tables_are_refused_in_one_line():
    ok = synthetic([({}, "healthy", 0.0, "um"), ({}, "spall", 5.0, "um")], snrs=(0.0,), seeds=3, records=(8.0,))
    with pytest.raises(ValueError, match=r"lacks the column\(s\) \['friction_mu'\]") as e:
        fm.fault_detectability_map(ok.drop(columns="friction_mu"))
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="fault_type \\['rust'\\] unknown"):
        fm.fault_detectability_map(ok.assign(fault_type="rust"))
    assert fm.is_fault_type("crack_straight_30deg") and not fm.is_fault_type("crack_straight_deg")
