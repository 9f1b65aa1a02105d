"""Faults through the transmission error (docs/faults.md): a spall, a pitch error and a missing tooth of pinion
tooth 0 written into the stiffness table as profile deviations e_i (v2) or a zero pair stiffness, and the runout
of pinion and gear as GearPair parameters. Checked against the static solution of the pair in contact: in
single contact the mesh deflection is N/k + e, so a defect adds exactly its depth to the transmission error;
without tooth 0 its neighbour carries alone, N/k_neighbour."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cemg.fmus.builder import ensure_fmu
from cemg.stiffness.faults import FaultError, ToothFaults, apply_faults, tooth0_rows
from cemg.stiffness.table_file import (FORMAT_LINE, FORMAT_LINE_V2, REFERENCE_DIR, kink_angles, read_table,
                                       write_table)

from fmu_driver import Extracted, Instance

H = 1e-5
TL = 2.825      # N.m, "25 lb"
W_SLOW = 1.0    # rad/s: quasi-static (the contact point moves 29 um/s; mesh modes near 3 kHz settle in ms)
HEALTHY = read_table(REFERENCE_DIR / "tvms_crack00.txt")
R_BP = HEALTHY.header["base_radius_p_m"]
S_START = HEALTHY.header["s_start_m"]


@pytest.fixture(scope="module")
def gearpair():
    ex = Extracted(ensure_fmu("GearPair"))
    yield ex
    ex.close()


def quasi_static(ex, table: Path, theta0: float, rotation: float, **params) -> dict:
    """The FMU alone at W_SLOW from the static start at theta0 (rad), no friction and no viscous loss, the motor
    torque that balances T_L; outputs over ``rotation`` (rad) of the pinion."""
    inst = Instance(ex)
    try:
        inst.setup(stiffness_table=str(table), mu=0.0, B_v=0.0, T_L=TL, w_m0=W_SLOW, theta_p0=theta0, **params)
        r_bp, r_bg = inst.get("r_bp", "r_bg")
        n = int(rotation / W_SLOW / H)
        r = inst.run(n, H, ["delta", "theta_p", "theta_g", "N_mesh", "y_p", "y_g", "K_mesh"],
                     {"T_e": np.full(n, TL * r_bp / r_bg)})
        assert inst.errors() == ""
    finally:
        inst.free()
    r["te"] = r_bp * r["theta_p"] - r_bg * r["theta_g"]       # loaded transmission error along the line of action
    r["s0"] = S_START + R_BP * np.mod(r["theta_p"], 2 * math.pi)  # tooth 0's contact point (in its engagement)
    return r


# ------------------------------------------------------------------ the table


def test_healthy_table_stays_v1_and_a_deviation_makes_v2(tmp_path):
    """No deviation: the writer writes the v1 file as before; a spall: v2 with e_i columns, read back exactly."""
    p1 = write_table(tmp_path / "h.txt", HEALTHY)
    assert p1.read_text().splitlines()[0] == FORMAT_LINE and read_table(p1).e_pairs is None
    spall = apply_faults(HEALTHY, ToothFaults(spall_depth_m=20e-6, spall_length_m=1e-3, spall_position_m=0.0))
    p2 = write_table(tmp_path / "s.txt", spall)
    lines = p2.read_text().splitlines()
    assert lines[0] == FORMAT_LINE_V2 and lines[[l.startswith("# columns") for l in lines].index(True)].endswith(
        "e_1_m e_2_m e_3_m")
    back = read_table(p2)
    np.testing.assert_array_equal(back.e_pairs, spall.e_pairs)
    np.testing.assert_array_equal(back.k_pairs, HEALTHY.k_pairs)
    assert back.header["spall_depth_m"] == 20e-6


def test_spall_sits_on_tooth_0_where_its_contact_point_is_inside():
    spall = apply_faults(HEALTHY, ToothFaults(spall_depth_m=5e-6, spall_length_m=2e-3, spall_position_m=2e-3))
    slot, rows = tooth0_rows(HEALTHY)
    s = HEALTHY.s_pairs[rows, slot]
    inside = np.abs(s - 2e-3) <= 1e-3
    np.testing.assert_array_equal(spall.e_pairs[rows, slot], np.where(inside, 5e-6, 0.0))
    assert np.count_nonzero(spall.e_pairs) == inside.sum()          # nowhere else, on no other tooth
    # its edges are kinks: both ends of the two cells where e jumps, besides the contact transitions
    extra = np.setdiff1d(kink_angles(spall.k_pairs, spall.s_pairs, spall.e_pairs), HEALTHY.kink_angles)
    first, last = rows[inside][0], rows[inside][-1]
    np.testing.assert_allclose(extra, 2 * np.pi * np.array([first - 1, first, last, last + 1]) / HEALTHY.n_points)


def test_pitch_error_and_missing_tooth_in_the_table():
    slot, rows = tooth0_rows(HEALTHY)
    assert rows[0] == 0 and rows[-1] * 2 * math.pi / HEALTHY.n_points == pytest.approx(
        (HEALTHY.header["s_end_m"] - S_START) / R_BP, abs=2 * math.pi / HEALTHY.n_points)
    pitch = apply_faults(HEALTHY, ToothFaults(pitch_error_m=-3e-6))
    assert np.all(pitch.e_pairs[rows, slot] == -3e-6) and np.count_nonzero(pitch.e_pairs) == rows.size
    missing = apply_faults(HEALTHY, ToothFaults(missing_tooth=True))
    assert np.all(missing.k_pairs[rows, slot] == 0) and missing.e_pairs is None
    np.testing.assert_allclose(missing.k_mesh, missing.k_pairs.sum(axis=1), rtol=1e-12)
    others = np.setdiff1d(np.arange(HEALTHY.n_points), rows)
    np.testing.assert_array_equal(missing.k_mesh[others], HEALTHY.k_mesh[others])


def test_broken_tooth_is_the_missing_tooth_because_both_crack_starts_lie_below_the_active_flank(tmp_path,
                                                                                                  monkeypatch):
    """A crack run through the tooth takes off the part above its mouth. Both crack starts of the model lie below
    the lowest point of the pinion flank in contact (the start of the path of contact), so no active flank is left:
    the case's broken tooth has the missing tooth's stiffness and deviation columns, and a header that says which."""
    from cemg.stiffness.geometry import GearPair
    from cemg.study.case import Case

    pair = GearPair()
    r_sap = float(pair.contact_radius_pinion(np.array([pair.s_start]))[0])
    for start in (pair.pinion.critical_point_30(), pair.pinion.point_at_radius(pair.pinion.r_b)):
        assert math.hypot(*start) < r_sap
    monkeypatch.setenv("CEMG_CACHE_DIR", str(tmp_path))
    broken, missing = Case(broken_tooth=True), Case(missing_tooth=True)
    tb, tm = read_table(broken.table_path()), read_table(missing.table_path())
    assert np.array_equal(tb.k_mesh, tm.k_mesh) and np.array_equal(tb.k_pairs, tm.k_pairs)
    assert np.array_equal(tb.deviations, tm.deviations) and np.array_equal(tb.s_pairs, tm.s_pairs)
    slot, rows = tooth0_rows(HEALTHY)
    assert np.all(tb.k_pairs[rows, slot] == 0) and np.all(HEALTHY.k_pairs[rows, slot] > 0)
    assert tb.header["broken_tooth"] == 1 and "missing_tooth" not in tb.header
    assert broken.name == "crack00_broken_25lb" and broken.labels()["broken_tooth"] is True
    assert "missing_tooth" not in broken.labels() and "broken_tooth" not in missing.labels()


@pytest.mark.parametrize("geometry", [dict(), dict(crack_path="lefm"), dict(crack_angle_deg=135.0)],
                         ids=["tian45", "lefm", "straight135"])
def test_a_100_percent_crack_is_not_a_broken_tooth(geometry):
    """Level 100 % puts the crack tip on the centreline (docs/crack_model.md): half the tooth still holds it, so the
    pair loses part of its stiffness but keeps carrying over its whole engagement, unlike the broken tooth."""
    from cemg.stiffness import StiffnessOptions
    from cemg.stiffness.geometry import GearPair
    from cemg.stiffness.model import pair_stiffness_along_path

    pair, options = GearPair(), StiffnessOptions(**geometry)
    s = np.linspace(pair.s_start, pair.s_end, 7)[1:-1]
    k0 = pair_stiffness_along_path(s, 0.0, pair, options)["k"]
    k100 = pair_stiffness_along_path(s, 100.0, pair, options)["k"]
    print("pair stiffness left by the 100 % crack:", np.round(k100 / k0, 3))
    assert np.all(k100 > 0.5 * k0) and np.all(k100 < k0)


@pytest.mark.parametrize("faults, words", [
    (ToothFaults(broken_tooth=True, pitch_error_m=1e-6), "a missing or broken tooth has no flank"),
    (ToothFaults(spall_depth_m=20e-6, spall_length_m=2e-3, spall_position_m=7.0e-3), "must lie on the path of contact"),
    (ToothFaults(spall_depth_m=20e-6, spall_length_m=0.0), "must be > 0"),
    (ToothFaults(spall_depth_m=-1e-6, spall_length_m=1e-3), "allowed 0 to 1000 um"),
    (ToothFaults(pitch_error_m=2e-3), "allowed -1000 to 1000 um"),
])
def test_bad_faults_are_refused_in_one_line(faults, words):
    with pytest.raises(FaultError, match=words) as e:
        apply_faults(HEALTHY, faults)
    assert "\n" not in str(e.value)


def test_square_wave_table_has_no_tooth_to_fault():
    with pytest.raises(FaultError, match="per-tooth model"):
        apply_faults(read_table(REFERENCE_DIR / "square_crack00.txt"), ToothFaults(missing_tooth=True))


def test_fmu_refuses_a_malformed_v2_table(gearpair, tmp_path):
    spall = apply_faults(HEALTHY, ToothFaults(spall_depth_m=20e-6, spall_length_m=1e-3))
    text = write_table(tmp_path / "s.txt", spall).read_text().splitlines()
    i = [not l.startswith("#") for l in text].index(True)
    text[i] = " ".join(text[i].split()[:-1])                     # one e_i missing in the first data row
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(text) + "\n")
    inst = Instance(gearpair)
    try:
        with pytest.raises(Exception):
            inst.setup(stiffness_table=str(bad))
        assert "expected 11 (theta, k_mesh and k_i, s_i, e_i for 3 pairs)" in inst.errors()
    finally:
        inst.free()


# ------------------------------------------------------------------ the FMU, quasi-static


@pytest.fixture(scope="module")
def spall_runs(gearpair, tmp_path_factory):
    """A 20 um spall, 1 mm long, centred on the pitch point (all in single contact: the default pair's single
    contact spans -1.16 to +1.19 mm), and the healthy pair; tooth 0 from s = -0.9 to +0.9 mm."""
    d = tmp_path_factory.mktemp("spall")
    spall = apply_faults(HEALTHY, ToothFaults(spall_depth_m=20e-6, spall_length_m=1e-3, spall_position_m=0.0))
    th0 = (-0.9e-3 - S_START) / R_BP
    return {name: quasi_static(gearpair, write_table(d / f"{name}.txt", t), th0, 1.8e-3 / R_BP)
            for name, t in (("healthy", HEALTHY), ("spall", spall))}


@pytest.mark.parametrize("lo_mm, hi_mm, expected", [(-0.35, -0.1, 20e-6), (-0.1, 0.1, 20e-6), (0.1, 0.35, 20e-6),
                                                    (-0.85, -0.6, 0.0), (0.65, 0.85, 0.0)])
def test_spall_adds_its_depth_to_the_static_transmission_error(spall_runs, lo_mm, hi_mm, expected):
    """Quasi-static, single contact: inside the defect (after the drop's transient, 0.15 mm from its edges) the
    transmission error and the mesh deflection exceed the healthy pair's by the depth (within 1 %); outside it
    they equal them (within 1 % of the depth), under the same mesh force."""
    h, s = spall_runs["healthy"], spall_runs["spall"]
    sel = (h["s0"] > lo_mm * 1e-3) & (h["s0"] < hi_mm * 1e-3)
    d_te = s["te"][sel] - h["te"][sel]
    d_delta = s["delta"][sel] - h["delta"][sel]
    print(f"s {lo_mm} to {hi_mm} mm: TE difference {d_te.min():.4e} to {d_te.max():.4e} m (depth 2e-5 m)")
    for d in (d_te, d_delta):
        assert np.all(np.abs(d - expected) <= 0.01 * 20e-6)
    assert s["N_mesh"][sel].mean() == pytest.approx(h["N_mesh"][sel].mean(), rel=0.01)


def test_missing_tooth_leaves_the_neighbour_alone(gearpair, tmp_path):
    """In what is double contact for the healthy pair (tooth 18 leaving, tooth 0 entering; theta_p 0.02 to
    0.19 rad), without tooth 0 the mesh deflection is the static N / k_18 of the neighbour alone, a jump from
    the healthy N / (k_0 + k_18) by the ratio of the stiffnesses (within 1 %)."""
    missing = apply_faults(HEALTHY, ToothFaults(missing_tooth=True))
    runs = {name: quasi_static(gearpair, write_table(tmp_path / f"{name}.txt", t), 0.02, 0.17)
            for name, t in (("healthy", HEALTHY), ("missing", missing))}
    th = runs["missing"]["theta_p"]
    sel = th > 0.03                                              # past the start's transient
    for name, table in (("healthy", HEALTHY), ("missing", missing)):
        r = runs[name]
        predicted = r["N_mesh"][sel] / table.at(r["theta_p"][sel])
        np.testing.assert_allclose(r["delta"][sel], predicted, rtol=0.01)
    slot, _ = tooth0_rows(HEALTHY)
    k0 = np.interp(th[sel], HEALTHY.theta_p, HEALTHY.k_pairs[:, slot])
    ratio = runs["missing"]["delta"][sel] / runs["healthy"]["delta"][sel]
    np.testing.assert_allclose(ratio, missing.at(th[sel]) ** -1 * (missing.at(th[sel]) + k0), rtol=0.01)
    print(f"missing tooth: deflection {ratio.min():.3f} to {ratio.max():.3f} x the healthy one")


@pytest.mark.parametrize("which", ["pinion", "gear"])
def test_runout_is_a_sinusoidal_transmission_error(gearpair, tmp_path, which):
    """10 um runout: quasi-static, the transmission error exceeds the healthy one by e sin(theta + phase) of the
    eccentric body (within 1 % of e)."""
    p = write_table(tmp_path / "h.txt", HEALTHY)
    e, phase = 10e-6, 0.7
    h = quasi_static(gearpair, p, 0.5, 0.4)
    r = quasi_static(gearpair, p, 0.5, 0.4, **{f"{which}_runout": e, f"{which}_runout_phase": phase})
    theta = r["theta_p"] if which == "pinion" else r["theta_g"]
    sel = r["theta_p"] > 0.52
    np.testing.assert_allclose(r["te"][sel] - h["te"][sel], e * np.sin(theta[sel] + phase), rtol=0, atol=0.01 * e)


# ------------------------------------------------------------------ the FMU at speed


def test_missing_tooth_at_speed_loses_and_regains_contact(gearpair, tmp_path):
    """At the operating speed the pair carries nothing while no tooth is in contact (tooth 18 has left at
    0.214 rad, tooth 1 enters at 2 pi/19 = 0.331 rad), the pinion runs ahead, tooth 1 strikes (an impact far
    above the static force), the gear rebounds and the contact is back before tooth 1's single contact ends;
    the run goes on without an error, every revolution alike."""
    missing = apply_faults(HEALTHY, ToothFaults(missing_tooth=True))
    inst = Instance(gearpair)
    n = 15000                                                     # 0.15 s, 3.7 revolutions
    try:
        inst.setup(stiffness_table=str(write_table(tmp_path / "m.txt", missing)))
        r_bp, r_bg = inst.get("r_bp", "r_bg")
        r = inst.run(n, H, ["N_mesh", "theta_p", "K_mesh"], {"T_e": np.full(n, TL * r_bp / r_bg + 0.002985 * 156.71)})
        assert inst.errors() == ""
    finally:
        inst.free()
    u = np.mod(r["theta_p"], 2 * math.pi)
    gap = (u > 0.22) & (u < 0.325)
    assert gap.any() and np.all(r["N_mesh"][gap] == 0.0) and np.all(r["K_mesh"][gap] == 0.0)
    static = TL / r_bg
    rev = np.floor(r["theta_p"] / (2 * math.pi))
    for k in range(int(rev.max())):
        this = rev == k
        impact = r["N_mesh"][this & (u > 0.32) & (u < 0.34)].max()
        back = r["N_mesh"][this & (u > 0.9) & (u < 1.2)]
        print(f"missing tooth, revolution {k}: impact {impact:.0f} N (static {static:.1f} N), after the rebound "
              f"{back.mean():.1f} N")
        assert impact > 10 * static
        assert np.all(back > 0.0) and back.mean() == pytest.approx(static, rel=0.2)


# ------------------------------------------------------------------ the case


def test_case_without_faults_keeps_its_labels_name_and_table():
    from cemg.study.case import FAULT_FIELDS, Case

    for case in (Case(), Case(crack_percent=40, load="50lb")):
        assert not set(FAULT_FIELDS) & set(case.labels())
        assert case.stiffness_table().startswith("tvms_crack") and "_sp" not in case.name
        assert "pinion_runout" not in case.scenario_doc()["fmus"]["mechanical"]["parameters"]


def test_case_faults_reach_the_table_the_parameters_and_the_labels(tmp_path, monkeypatch):
    from cemg.study.case import Case

    monkeypatch.setenv("CEMG_CACHE_DIR", str(tmp_path))
    spall = Case(spall_depth_um=20, spall_length_mm=1, spall_position_mm=0, gear_runout_um=10)
    doc = spall.scenario_doc()
    gear = doc["fmus"]["mechanical"]["parameters"]
    assert gear["gear_runout"] == 10e-6 and "pinion_runout" not in gear
    table = read_table(gear["stiffness_table"])
    assert Path(gear["stiffness_table"]).parent == tmp_path / "stiffness"
    assert table.e_pairs.max() == 20e-6 and table.header["spall_length_m"] == 1e-3
    # the spall at 0 mm is labelled at 0 mm; the absent faults are not labelled
    assert {k: doc["labels"][k] for k in ("spall_depth_um", "spall_length_mm", "spall_position_mm",
                                          "gear_runout_um")} == dict(spall_depth_um=20, spall_length_mm=1,
                                                                     spall_position_mm=0, gear_runout_um=10)
    assert "pitch_error_um" not in doc["labels"] and "missing_tooth" not in doc["labels"]
    # the table is cached by what determines it; a missing tooth is another table, a pitch error another
    assert spall.stiffness_table() == gear["stiffness_table"]
    others = {Case(missing_tooth=True).stiffness_table(), Case(pitch_error_um=5).stiffness_table(),
              Case(crack_percent=60, pitch_error_um=5).stiffness_table()}
    assert len(others | {gear["stiffness_table"]}) == 4
    assert len({Case(spall_depth_um=20, spall_length_mm=1).name, Case(spall_depth_um=20, spall_length_mm=2).name,
                Case(pinion_runout_um=10).name, Case(gear_runout_um=10).name}) == 4


@pytest.mark.parametrize("kwargs, message", [
    (dict(spall_depth_um=-5, spall_length_mm=1), r"spall_depth_um = -5 must be a number in \[0, 1000\]"),
    (dict(spall_depth_um=20), r"spall_depth_um = 20 needs spall_length_mm > 0"),
    (dict(spall_length_mm=2), r"need spall_depth_um > 0"),
    (dict(pinion_runout_um=float("nan")), r"pinion_runout_um = nan must be a number"),
    (dict(missing_tooth="yes"), r"missing_tooth = 'yes' must be true or false"),
    (dict(missing_tooth=True, pitch_error_um=3), r"a missing tooth has no spall or pitch error"),
    (dict(broken_tooth=1), r"broken_tooth = 1 must be true or false"),
    (dict(broken_tooth=True, missing_tooth=True), r"a broken tooth .* is not also missing"),
    (dict(broken_tooth=True, crack_percent=60), r"broken_tooth with crack_percent = 60: .* give crack_percent = 0"),
    (dict(spall_depth_um=20, spall_length_mm=2, spall_position_mm=9), r"must lie on the path of contact"),
])
def test_bad_fault_cases_are_refused_in_one_line(tmp_path, monkeypatch, kwargs, message):
    from cemg.study.case import Case, CaseError

    monkeypatch.setenv("CEMG_CACHE_DIR", str(tmp_path))
    with pytest.raises(CaseError, match=message) as e:
        Case(**kwargs).scenario_doc()
    assert "\n" not in str(e.value)


def test_faults_are_sweep_axes(tmp_path, monkeypatch):
    """Every fault field of the Case is a grid axis of the sweep specification, and a grid over them gives
    one case per point with its own table."""
    from cemg.study.case import FAULT_FIELDS
    from cemg.study.sweep import _template_doc
    from cemg.study.sweep_spec import CASE_AXES, load_spec

    monkeypatch.setenv("CEMG_CACHE_DIR", str(tmp_path))
    assert set(FAULT_FIELDS) <= set(CASE_AXES)
    spec_file = tmp_path / "faults.toml"
    spec_file.write_text('[sweep]\nscenario = "default"\n[grid]\nspall_depth_um = [5, 20]\nspall_length_mm = [1.0]\n'
                         'pinion_runout_um = [0, 10]\n[analysis]\nchannels = ["mechanical.y_p"]\n')
    spec = load_spec(spec_file)
    cases = [_template_doc(spec, values)[1] for values in spec.points()]
    assert [c.spall_depth_um for c in cases] == [5, 5, 20, 20]
    assert [c.pinion_runout_um for c in cases] == [0, 10, 0, 10]
    assert len({c.stiffness_table() for c in cases}) == 2 and len({c.name for c in cases}) == 4


# ------------------------------------------------------------------ the numerical line with a spall's kinks


@pytest.mark.slow
def test_spall_kinks_keep_the_numerical_line_out(tmp_path):
    """A 0.1 um spall (shallower than the static deflection, about 0.15 um in double contact at 25 lb, so the
    pair never separates): its two edges add four kinks; with the split the envelope line at f_num = |1/h -
    N f_mesh| stays at most 2e-13 m in y_p and 2e-9 A in i_as, without it at least 10 times that (docs/kinks.md;
    2 f_num is not checked: at 1 Hz resolution it lies 4 bins from the spall's own 2 f_p line, whose Hann
    leakage is as large as the limit)."""
    from cemg.cosim.cosim_master import run_scenario

    from shipped_scenarios import scenario
    from test_kinks import SETTLE, WINDOW, _at, _lines

    table = write_table(tmp_path / "spall.txt", apply_faults(HEALTHY, ToothFaults(
        spall_depth_m=0.1e-6, spall_length_m=1e-3, spall_position_m=0.0)))
    for split in (True, False):
        df = run_scenario(scenario("default", settle=SETTLE, duration=WINDOW, stiffness_table=str(table),
                                   split_at_kinks=split), write=False, progress=False)
        f_p, f_num, sp = _lines(df)
        y, i = _at(sp["mechanical.y_p"], f_num), _at(sp["electrical.i_as"], f_num)
        print(f"0.1 um spall, split {split}: f_num {f_num:.3f} Hz, y_p {y:.2e} m, i_as {i:.2e} A "
              f"(spall's own f_p line in y_p: {_at(sp['mechanical.y_p'], f_p):.2e} m)")
        if split:
            assert y <= 2e-13 and i <= 2e-9
        else:
            assert y > 10 * 2e-13 and i > 10 * 2e-9


@pytest.mark.slow
@pytest.mark.parametrize("fault, y_max_m, i_max_a", [
    (ToothFaults(spall_depth_m=20e-6, spall_length_m=1e-3, spall_position_m=0.0), 3e-13, 2e-9),
    (ToothFaults(missing_tooth=True), 3e-12, 5e-9)], ids=["spall 20 um", "missing tooth"])
def test_contact_loss_leaves_no_numerical_line(tmp_path, fault, y_max_m, i_max_a):
    """A 20 um spall on the pitch point: the pair loses contact inside it (single contact, nothing else carries),
    strikes at its exit edge and rebounds; a missing tooth: no pair carries until the next tooth enters and
    strikes. Each rebound ends where the mesh damping pulls the force to 0 before the gap opens (the no-tension
    clamp, a kink at no fixed angle), and each re-contact switches the damping on, a jump of the right-hand side.
    Located and bracketed by short steps (docs/faults.md, "Kinks and contact events"), they leave the envelope
    line at f_num = |1/h - N f_mesh| over 4 s (0.25 Hz bins; at 1 s the Hann leakage of the faults' own lines at
    k f_p is already 2e-13 m there) at most y_max_m in y_p and i_max_a in i_as. Before, a step ended on the
    clamp's kink only by chance and crossed each jump with one of its RK4 stages: spall 1.26e-12 m and 1.26e-9 A,
    missing tooth 1.54e-11 m and 6.7e-8 A. Under the zero-order-hold coupling, so that the line measures the FMU's
    own integration: the default extrapolated coupling's step means modulate the motor torque with the step's
    phase too, and the spall's line reads 3.46e-13 m there (5.83e-10 A; docs/faults.md)."""
    from cemg.cosim.cosim_master import run_scenario

    from shipped_scenarios import scenario
    from test_kinks import SETTLE, _at, _lines

    table = write_table(tmp_path / "fault.txt", apply_faults(HEALTHY, fault))
    df = run_scenario(scenario("default", settle=SETTLE, duration=4.0, coupling="zoh", stiffness_table=str(table)),
                      write=False, progress=False)
    f_p, f_num, sp = _lines(df)
    y, i = _at(sp["mechanical.y_p"], f_num), _at(sp["electrical.i_as"], f_num)
    print(f"{fault}: f_num {f_num:.3f} Hz, y_p {y:.2e} m, i_as {i:.2e} A "
          f"(the fault's own f_p line in y_p: {_at(sp['mechanical.y_p'], f_p):.2e} m)")
    assert y <= y_max_m and i <= i_max_a


@pytest.mark.slow
def test_a_separating_spall_lines_converge_at_the_default_step(tmp_path):
    """The lines a 20 um x 2 mm spall puts at f_p and 2 f_p (envelopes of y_p and i_as, bench/bench_faults.py's
    spall) agree at the default 10 us with the run at 4 sub-steps (2.5 us) to 0.05 %: the strikes and rebounds
    are integrated without a first-order error. Before the contact events were bracketed (docs/faults.md, "Kinks
    and contact events") the default step was 0.41 % low in y_p and 0.69 % in i_as at f_p."""
    from cemg.cosim.cosim_master import run_scenario

    from shipped_scenarios import scenario
    from test_kinks import SETTLE, WINDOW, _at, _lines

    table = write_table(tmp_path / "spall.txt", apply_faults(HEALTHY, ToothFaults(
        spall_depth_m=20e-6, spall_length_m=2e-3, spall_position_m=0.0)))
    amp = {}
    for n in (1, 4):
        df = run_scenario(scenario("default", settle=SETTLE, duration=WINDOW, stiffness_table=str(table),
                                   n_substeps=n), write=False, progress=False)
        f_p, _, sp = _lines(df)
        amp[n] = np.array([_at(sp[col], k * f_p) for col in ("mechanical.y_p", "electrical.i_as") for k in (1, 2)])
    dev = np.abs(amp[1] / amp[4] - 1)
    print("10 us against 2.5 us, y_p f_p / 2 f_p, i_as f_p / 2 f_p:", " ".join(f"{100 * d:.3f} %" for d in dev))
    assert np.all(dev < 5e-4)


# ------------------------------------------------------------------ the Modelica package's C reader


def test_modelica_reader_reads_v2_and_its_model_refuses_deviations(tmp_path):
    """The shared C reader (compiled as the Modelica package includes it) reads a v2 table's stiffness and kinks
    like the v1 table's plus the spall's four; its whole-mesh opener cemg_stiffness_table_open refuses it in one
    line, never a silent drop of the deviations. (CEMG.GearPair's external object opens v2 tables through
    cemg_stiffness_pairs.c and takes the per-pair contact: tests/modelica/test_modelica_pairs.py.)"""
    import shutil
    import subprocess

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    source = Path(__file__).resolve().parents[2] / "modelica" / "CEMG" / "Resources" / "C-Sources" / \
        "cemg_stiffness_table.c"
    (tmp_path / "ModelicaUtilities.h").write_text("void ModelicaFormatError(const char *fmt, ...);\n")
    (tmp_path / "main.c").write_text(
        f'#include <stdarg.h>\n#include <stdio.h>\n#include <stdlib.h>\n#include "{source}"\n'
        "void ModelicaFormatError(const char *fmt, ...) { va_list ap; va_start(ap, fmt); vprintf(fmt, ap);\n"
        "  va_end(ap); exit(3); }\n"
        "int main(int argc, char **argv) { char err[5000]; (void)argc;\n"
        "  CemgTable *T = cemg_table_load(argv[1], 19, 48, 0.0032, 20, 0.016, err, sizeof err);\n"
        "  if (!T) { printf(\"%s\", err); return 1; }\n"
        '  printf("%d %.17g %d\\n", T->n_kinks, T->k_mean, T->has_dev); cemg_table_free(T);\n'
        "  cemg_stiffness_table_close(cemg_stiffness_table_open(argv[1], 19, 48, 0.0032, 20, 0.016)); return 0; }\n")
    exe = tmp_path / "reader"
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-I", str(tmp_path), "-o", str(exe), str(tmp_path / "main.c"),
                    "-lm"], check=True, capture_output=True, text=True)
    spall = write_table(tmp_path / "s.txt", apply_faults(HEALTHY, ToothFaults(
        spall_depth_m=20e-6, spall_length_m=2e-3, spall_position_m=2e-3)))
    healthy = write_table(tmp_path / "h.txt", HEALTHY)
    ok = subprocess.run([str(exe), str(healthy)], capture_output=True, text=True)
    assert ok.returncode == 0
    bad = subprocess.run([str(exe), str(spall)], capture_output=True, text=True)
    first, message = bad.stdout.split("\n", 1)
    n_kinks, k_mean, has_dev = first.split()
    assert int(n_kinks) == len(HEALTHY.kink_angles) + 4 and int(has_dev) == 1
    assert float(k_mean) == pytest.approx(float(ok.stdout.split()[1]), rel=1e-15)
    assert bad.returncode == 3 and "has profile deviations" in message and "use the GearPair FMU" in message
    assert "\n" not in message


@pytest.mark.parametrize("pitch_um", [0.05, 1.0])
@pytest.mark.parametrize("mu", [0.0, 0.06])
def test_static_start_with_deviations_is_an_equilibrium(gearpair, tmp_path, pitch_um, mu):
    """start_static with a pitch error of tooth 0 and a pinion runout, in what is double contact for the healthy
    pair: 0.05 um keeps both pairs loaded, 1 um leaves tooth 18 alone (the deflection is about 0.2-0.4 um); the
    start state (found with the pairs taken in the order of their offsets, and the friction shares of the loaded
    pairs) does not move under the shaft torque that holds it."""
    table = write_table(tmp_path / "p.txt", apply_faults(HEALTHY, ToothFaults(pitch_error_m=pitch_um * 1e-6)))
    inst = Instance(gearpair)
    try:
        inst.setup(stiffness_table=str(table), theta_p0=0.1, w_m0=0.0, mu=mu, B_v=0.0, pinion_runout=2e-6)
        N0, T_s = inst.get("N_mesh", "T_shaft")
        r = inst.run(200, 1e-6, ["N_mesh", "a_yp"], {"T_e": np.full(200, T_s)})
        assert inst.errors() == ""
    finally:
        inst.free()
    assert np.ptp(r["N_mesh"]) < 1e-6 * N0 and np.abs(r["a_yp"]).max() < 1e-6
