"""The GearPair ends an RK4 step on every kink of its stiffness table (docs/kinks.md).

A step that holds a kink of the interpolated table (a single/double-contact transition, or the pitch point where
the friction reverses) has an error that depends on where in the step the kink falls; that position repeats at
f_num = |1/h - N f_mesh| and puts a numerical line into the healthy spectra (10.48 Hz at 10 us). These tests
check where the table's kinks are, that the FMU's step split removes the line without touching the physics,
and that it cuts correctly in both directions of rotation and several times within one step.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cemg.analysis.envelope import envelope_spectrum
from cemg.cosim.cosim_master import run_scenario
from cemg.fmus.builder import ensure_fmu
from cemg.stiffness.geometry import GearPair
from cemg.stiffness.table_file import REFERENCE_DIR, kink_angles, read_table

from fmu_driver import Extracted, Instance
from reference_models import GearParams, MotorParams, coupled_rk4, gear_rk4, resolve_table_spec
from shipped_scenarios import scenario

H = 1e-5
Z_P = 19
# s: the shipped settling time (at 0.6 s a decaying 28 Hz transient of the current still shows); 1 Hz bins
SETTLE, WINDOW = 1.0, 1.0


def _lines(df, h_int=H):
    """f_p, f_num = |1/h_int - N f_mesh| (Hz; h_int the GearPair's internal step) and the Hann-windowed envelope
    spectra of y_p and i_as."""
    th, t = df["mechanical.theta_p"].to_numpy(), df["time"].to_numpy()
    f_p = (th[-1] - th[0]) / (t[-1] - t[0]) / (2 * math.pi)
    f_mesh = Z_P * f_p
    f_num = abs(1 / h_int - round(1 / (h_int * f_mesh)) * f_mesh)
    spectra = {}
    for col in ("mechanical.y_p", "electrical.i_as"):
        x = df[col].to_numpy()
        spectra[col] = envelope_spectrum(x - x.mean(), 1 / H, window="hann")
    return f_p, f_num, spectra


def _at(spectrum, f0):
    f, a = spectrum
    return float(a[np.abs(f - f0) <= 1.5 * (f[1] - f[0])].max())


@pytest.fixture(scope="module")
def healthy():
    """The default case (healthy, 25 lb, 10 us) with the split off, on, and on with 2 sub-steps."""
    out = {}
    for key, params in (("off", dict(split_at_kinks=False)), ("on", {}), ("on2", dict(n_substeps=2))):
        out[key] = run_scenario(scenario("default", settle=SETTLE, duration=WINDOW, **params), write=False,
                                progress=False)
    return out


# ------------------------------------------------------------------ the table


@pytest.mark.parametrize("name", ["tvms_crack00.txt", "square_crack00.txt", "tvms_crack60_50lb.txt"])
def test_kinks_are_the_cells_of_the_contact_transitions_and_the_pitch_point(name):
    """The recorded kinks are the two ends of the table cells that hold an exact contact event of the
    geometry: pinion tooth i enters at 2 pi i/Z_p, passes the pitch point -s_start/r_bp later and leaves
    (s_end - s_start)/r_bp after its entry (rotation = path length along the line of action / r_bp)."""
    t = read_table(REFERENCE_DIR / name)
    k = t.kink_angles
    np.testing.assert_array_equal(k, kink_angles(t.k_pairs, t.s_pairs))   # the header is the table's
    pair = GearPair()
    r_bp = pair.pinion.r_b
    entry = 2 * math.pi * np.arange(Z_P) / Z_P
    events = np.concatenate([entry, entry - pair.s_start / r_bp, entry + (pair.s_end - pair.s_start) / r_bp])
    events = np.mod(events, 2 * math.pi)
    cell = 2 * math.pi / t.n_points
    grid = k / cell                                   # kinks in grid cells (whole numbers)
    np.testing.assert_allclose(grid, np.round(grid), rtol=0, atol=1e-6)

    def cells_apart(a, b):                            # periodic distance in cells
        d = np.abs(np.mod(a - b, t.n_points))
        return np.minimum(d, t.n_points - d)

    # every event has a kink within one cell, and every kink is within one cell of an event
    for e in events / cell:
        assert cells_apart(grid, e).min() <= 1 + 1e-9, f"{name}: no kink within a cell of {e * cell:.6f} rad"
    for g in grid:
        assert cells_apart(events / cell, g).min() <= 1 + 1e-9, f"{name}: kink at {g * cell:.6f} rad has no event"
    assert len(k) == 6 * Z_P   # 3 events per tooth, 2 cell ends each


@pytest.mark.parametrize("value, words", [
    ("0.3 0.2", "above the one before it"),
    ("0.1 7.0", "in [0, 2 pi)"),
    ("0.1 abc", "is not a number"),
])
def test_bad_kink_angles_are_refused(tmp_path, value, words):
    src = (REFERENCE_DIR / "square_crack00.txt").read_text().splitlines()
    lines = [f"# kink_angles_rad = {value}" if ln.startswith("# kink_angles_rad") else ln for ln in src]
    path = tmp_path / "bad_kinks.txt"
    path.write_text("\n".join(lines) + "\n")
    ex = Extracted(ensure_fmu("GearPair"))
    try:
        inst = Instance(ex)
        with pytest.raises(Exception):
            inst.setup(stiffness_table=str(path))
        text = inst.errors()
        assert str(path) in text and "kink_angles_rad" in text and words in text, text
        inst.free()
    finally:
        ex.close()


# ------------------------------------------------------------------ the step split in the FMU


@pytest.mark.parametrize("w_m0", [156.71, -156.71])
def test_split_equals_the_reference_in_both_directions_with_several_kinks_per_step(w_m0):
    """At a communication step of 30 us (2.8 table cells: the two kinks at the ends of a transition's cell often
    fall into one step) and in both directions of rotation, the FMU's cut steps equal the independent reference
    model's to round-off; and they are closer to a fine-step solution than the uncut steps. Backwards, the
    drive flanks stay loaded (the same torques, the pinion turning the other way for the 60 ms of the run)."""
    table = resolve_table_spec("square_crack60.txt")
    h, n = 3e-5, 2000
    te = np.full(n, 1.12)
    names = ["y_p", "theta_p", "w_p", "x_p"]
    ex = Extracted(ensure_fmu("GearPair"))
    try:
        runs = {}
        for split in (True, False):
            inst = Instance(ex)
            inst.setup(stiffness_table=table, w_m0=w_m0, split_at_kinks=split)
            runs[split] = inst.run(n, h, names, {"T_e": te})
            inst.free()
    finally:
        ex.close()
    gp = dict(table_path=table, w_m0=w_m0)
    ref = gear_rk4(GearParams(**gp), te, h)
    for name in names:
        scale = np.max(np.abs(ref[name]))
        assert np.max(np.abs(runs[True][name] - ref[name])) < 1e-6 * scale, name
    assert np.sign(runs[True]["w_p"]).min() == np.sign(runs[True]["w_p"]).max() == np.sign(w_m0)
    fine = gear_rk4(GearParams(split_at_kinks=False, **gp), np.repeat(te, 64), h / 64)
    err = {s: np.sqrt(np.mean((runs[s]["y_p"] - fine["y_p"][63::64]) ** 2)) for s in (True, False)}
    print(f"y_p RMS error at 30 us against 30/64 us: split {err[True]:.2e} m, fixed {err[False]:.2e} m")
    assert err[True] < 0.75 * err[False]    # the smooth part of the RK4 error at 30 us stays


# ------------------------------------------------------------------ the coupled runs


def test_numerical_line_is_gone(healthy):
    """Default case at 10 us: with the split, the envelope lines at f_num and 2 f_num are at most 2e-13 m (y_p)
    and 2e-9 A (i_as), with 1 and 2 sub-steps (f_num of the internal step: 10.48 and 20.95 Hz); without it
    they are at least 10 times larger."""
    for key, run in healthy.items():
        _, f_num, sp = _lines(run, H / 2 if key == "on2" else H)
        amps = {col: (_at(s, f_num), _at(s, 2 * f_num)) for col, s in sp.items()}
        print(f"{key}: f_num {f_num:.3f} Hz, y_p {amps['mechanical.y_p'][0]:.2e} / {amps['mechanical.y_p'][1]:.2e} m, "
              f"i_as {amps['electrical.i_as'][0]:.2e} / {amps['electrical.i_as'][1]:.2e} A")
        y, i = amps["mechanical.y_p"], amps["electrical.i_as"]
        if key == "off":
            assert y[0] > 10 * 2e-13 and max(i) > 10 * 2e-9, "the line this test looks for is not there"
        else:
            assert max(y) <= 2e-13 and max(i) <= 2e-9, key


@pytest.mark.parametrize("crack", [20])
def test_crack_lines_are_unchanged(crack):
    """The once-per-revolution lines of a cracked pinion (y_p and i_as envelopes at f_p and 2 f_p) differ by
    less than 1 % with the split on and off: the 20 % crack, whose lines are the size of the numerical line
    without the split (bench/bench_kinks.py prints 20, 40 and 60 %)."""
    sp = {}
    for split in (False, True):
        df = run_scenario(scenario(f"crack{crack}_25lb", settle=SETTLE, duration=WINDOW, split_at_kinks=split),
                          write=False, progress=False)
        f_p, _, sp[split] = _lines(df)
    for col in ("mechanical.y_p", "electrical.i_as"):
        for k in (1, 2):
            off, on = _at(sp[False][col], k * f_p), _at(sp[True][col], k * f_p)
            print(f"crack {crack} %, {col} at {k} f_p: off {off:.4e}, on {on:.4e} ({100 * (on / off - 1):+.2f} %)")
            assert on == pytest.approx(off, rel=0.01), (col, k)


def test_converges_to_the_fine_step_monolithic_reference_at_least_as_well():
    """Over the first 0.2 s from the start, y_p and i_as of the 10 us co-simulation are at least as close to
    the coupled system integrated as one RK4 system at 10/4 us as without the split (to 0.1 %: over the start
    transient the distance is the co-simulation coupling error, which the split does not touch)."""
    n, r = 20000, 4
    sc = scenario("default", settle=0.0, duration=n * H)
    mech = sc.fmus["mechanical"].parameters
    gp = GearParams(T_L=mech["T_L"], w_m0=mech["w_m0"], table_path=resolve_table_spec(mech["stiffness_table"]))
    ref = coupled_rk4(gp, MotorParams(), n * r, H / r)
    dist = {}
    for split in (False, True):
        sc = scenario("default", settle=0.0, duration=n * H, split_at_kinks=split)
        sc.coupling = "zoh"  # the coupling error this test's claim is about (the default extrapolation's is smaller)
        df = run_scenario(sc, write=False, progress=False)
        dist[split] = {key: np.sqrt(np.mean((df[col].to_numpy()[1:] - ref[key][r - 1::r][:n - 1]) ** 2))
                       for col, key in (("mechanical.y_p", "y_p"), ("electrical.i_as", "i_as"))}
    print(f"RMS distance to the monolithic reference: off {dist[False]}, on {dist[True]}")
    for key in ("y_p", "i_as"):
        assert dist[True][key] <= dist[False][key] * 1.001, key


def test_split_off_is_the_fixed_step_integrator(tmp_path):
    """split_at_kinks = false gives the plain fixed-step RK4, bit for bit: a table written without kinks (the
    key removed) is integrated exactly as the same table with the split off."""
    src = read_table(REFERENCE_DIR / "square_crack60.txt")
    lines = [ln for ln in (REFERENCE_DIR / "square_crack60.txt").read_text().splitlines()
             if not ln.startswith("# kink_angles_rad")]
    bare = tmp_path / "no_kinks.txt"
    bare.write_text("\n".join(lines) + "\n")
    assert src.n_points == read_table(bare).n_points
    ex = Extracted(ensure_fmu("GearPair"))
    try:
        out = []
        for table, split in ((bare, True), (REFERENCE_DIR / "square_crack60.txt", False)):
            inst = Instance(ex)
            inst.setup(stiffness_table=str(table), split_at_kinks=split)
            out.append(inst.run(3000, H, ["y_p", "w_p"], {"T_e": np.full(3000, 1.12)}))
            inst.free()
    finally:
        ex.close()
    for name in ("y_p", "w_p"):
        np.testing.assert_array_equal(out[0][name], out[1][name])
