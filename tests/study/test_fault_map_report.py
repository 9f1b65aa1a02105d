"""The report over fault types (cemg.study.fault_map_report) on a synthetic methods table whose answers are
known by construction: a spall that the vibration sees from 0 dB and the current from +10 dB (a match within
10 dB), its small size only the vibration sees; a gear runout the current's features do not move with at all
(physically absent, not noise-limited); a vf drive under which the current sees the spall from -10 dB; a
sensor preset (20 dB into the synthetic effect) through which the vibration sees the small spall and the current the large. The report must state each of these numbers."""
import numpy as np
import pytest
from test_fault_map import synthetic

from cemg.study import fault_map_report as fr
from cemg.study.fault_map import fault_detectability_map

SNRS = (-10.0, 0.0, 10.0, 20.0, np.inf)
#: (channel, fault, supply, size) -> the lowest SNR (dB) from which the channel's signature is strong
FROM = {("vibration", "spall", "dol", 50.0): 0.0, ("vibration", "spall", "dol", 5.0): 20.0,
        ("current", "spall", "dol", 50.0): 10.0, ("current", "spall", "vf_drive", 50.0): -10.0,
        ("vibration", "spall", "vf_drive", 50.0): 0.0, ("vibration", "gear_runout", "dol", 50.0): -10.0}
CURRENT_METHOD = "mcsa_sideband_db"


def effect(name, point, snr):
    cond, ftype, size, channel = point
    strong = name == (CURRENT_METHOD if channel == "current" else "tsa_kurtosis")
    start = FROM.get((channel, ftype, cond.get("supply", "dol"), size)) if strong else None
    return 20.0 if start is not None and snr >= start else 0.0


@pytest.fixture(scope="module")
def fmap():
    points = []
    for supply in ("dol", "vf_drive"):
        points += [(dict(supply=supply), f, s, "um") for f, s in
                   (("healthy", 0.0), ("spall", 5.0), ("spall", 50.0), ("gear_runout", 10.0), ("gear_runout", 50.0))]
    methods = synthetic(points, snrs=SNRS, seeds=10, records=(8.0,), effect=effect, rng=1)
    # the preset: one cell with no SNR of its own; the current sees the 50 um spall through it
    preset = synthetic([({}, "healthy", 0.0, "um"), ({}, "spall", 5.0, "um"), ({}, "spall", 50.0, "um")],
                       snrs=(20.0,), seeds=10, records=(8.0,), effect=effect, rng=2)
    preset = preset.assign(measurement="daq24", snr_db=np.nan, snr_fluctuating_db=55.0, snr_as_given_db=61.0)
    import pandas as pd

    return fault_detectability_map(pd.concat([methods, preset], ignore_index=True))


@pytest.fixture(scope="module")
def report(fmap, tmp_path_factory):
    out = tmp_path_factory.mktemp("fault_report")
    lines, figures = fr.fault_map_sections(fmap, out, figures=False)
    return "\n".join(lines), figures, out


def section(text, fault):
    return text.split(f"### {fault}")[1].split("### ")[0]


def test_base_answers_state_both_conventions_and_the_match(report):
    text, _, _ = report
    spall = section(text, "spall")
    big = next(line for line in spall.splitlines() if line.startswith("| 20 N.m | 8 s | 50 um"))
    assert "| +0 dB (fluctuating; +3.0 dB as given)" in big and "| tsa_kurtosis: +0 dB (fluctuating; +3.0 dB" in big
    assert f"| {CURRENT_METHOD}: +10 dB (fluctuating; +13.0 dB as given) |" in big
    assert "the current needs 10 dB more SNR than the vibration: matches within 10 dB" in big
    small = next(line for line in spall.splitlines() if line.startswith("| 20 N.m | 8 s | 5 um"))
    assert "+20 dB (fluctuating" in small and "the current never detects it" in small


def test_where_the_current_never_detects_the_report_says_why(report):
    runout = section(report[0], "gear runout")
    assert "the current never detects 50 um at a finite SNR" in runout
    assert "AUC 0.5" in runout and "physically absent" in runout
    assert "noise-limited" not in runout
    small = next(line for line in runout.splitlines() if line.startswith("| 20 N.m | 8 s | 10 um"))
    assert small.endswith("| never [never] | never [never] | -: never | -: never | neither channel detects it |")


def test_one_factor_variations_move_the_answer(report):
    spall = section(report[0], "spall")
    supply = spall.split("Varying the supply alone")[1].split("Varying")[0]
    vf = next(line for line in supply.splitlines() if line.startswith("| vf_drive"))
    assert "| -10 dB (fluctuating; -7.0 dB as given) |" in vf and "needs 10 dB less SNR than the vibration" in vf
    preset = spall.split("Varying the sensor preset alone")[1]
    row = next(line for line in preset.splitlines() if line.startswith("| daq24"))
    assert "+55.0 / +61.0 dB" in row and row.endswith("| 5 um | 50 um |")


def test_chance_count(report, fmap):
    from cemg.study.fault_map import expected_chance_detections

    n, expected = expected_chance_detections(fmap)
    assert f"Among the map's {n} noisy single-method" in report[0] and f"about {expected:.1f} detections" in report[0]


def test_heat_maps_one_per_fault_type_linked_from_the_report(fmap, tmp_path):
    lines, figures = fr.fault_map_sections(fmap, tmp_path)
    assert set(figures) == {"spall", "gear_runout"}
    for path in figures.values():
        assert path.stat().st_size > 10_000 and path.relative_to(tmp_path).as_posix() in "\n".join(lines)


def test_a_base_condition_the_map_lacks_is_refused_in_one_line(fmap):
    with pytest.raises(ValueError, match=r"base condition's speed_Hz = 30 is not in the map \(it holds 25\.0\)"):
        fr.base_condition(fmap, {"speed_Hz": 30})


def test_written_map_reads_back_as_computed(fmap, tmp_path):
    """fault_map.csv holds the map as computed (the CSV loses no row and no number)."""
    import pandas as pd

    methods = synthetic([({}, "healthy", 0.0, "%"), ({}, "crack_lefm", 40.0, "%")], snrs=(0.0, np.inf), seeds=5,
                        records=(8.0,), effect=lambda n, p, s: 2.0 * (p[1] == "crack_lefm"))
    res = fr.write_fault_map(methods, tmp_path, figures=False)
    back = pd.read_csv(res["map"])
    assert len(back) == len(res["map_table"]) and back["smallest_size"].equals(res["map_table"]["smallest_size"])
    assert np.allclose(back["auc_max_size"], res["map_table"]["auc_max_size"])
    assert len(pd.read_csv(res["aucs"])) == len(back[~back["method"].isin(["any", "any_bonferroni"])])


def test_a_fault_run_only_away_from_the_base_is_said_so(tmp_path):
    """A spall run only under the vf drive: its section says it was not run at the base condition, draws no
    heat map, and still gives the supply's variation."""
    points = [({}, "healthy", 0.0, "um"), (dict(supply="vf_drive"), "healthy", 0.0, "um"),
              (dict(supply="vf_drive"), "spall", 50.0, "um"), ({}, "pinion_runout", 10.0, "um")]
    fmap = fault_detectability_map(synthetic(points, snrs=(0.0, np.inf), seeds=4, records=(8.0,)))
    lines, figures = fr.fault_map_sections(fmap, tmp_path)
    spall = section("\n".join(lines), "spall")
    assert "Not run at the base condition (supply = dol" in spall and "| vf_drive |" in spall
    assert set(figures) == {"pinion_runout"}
