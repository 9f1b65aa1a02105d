"""Benchmark: the numerical line of the GearPair's RK4 step crossing the stiffness table's kinks, with the
step split at the kinks (``split_at_kinks = true``, the default) and without, side by side in one run.

    python bench/bench_kinks.py [--duration 4.0] [--settle 1.0] [--cracks 0,20,40,60] [--substeps 1,4]
                                [--reference-refinement 8] [--repeat 3]

For the default case (healthy, "25 lb", 10 us) it prints the envelope-spectrum amplitudes of y_p and i_as
at the numerical line f_num = |1/h_int - N f_mesh| (h_int = 10 us / n_substeps the GearPair's internal step, N
the integer nearest 1/(h_int f_mesh), f_mesh = Z_p times the mean pinion speed of the run) and at 2 f_num,
with the split on and off and for each ``n_substeps``; for each
crack level the once-per-revolution lines (k f_p, k = 1..3, in the y_p envelope; f_s +- k f_p sidebands in
the i_as spectrum) with the split on and off; the RMS distance of y_p and i_as over the first 0.5 s of the
co-simulation at 10 us, split on and off, to a fine-step monolithic reference (the coupled system as one
RK4 system at 10 us / --reference-refinement with the split, tests/reference_models.py); and the wall time
of the 4 s coupled run with the split off and on, alternated --repeat times (best of each), in this run.
Spectra: cemg.analysis.envelope.envelope_spectrum with the Hann window (the rectangular window's leakage
floor, about 4e-13 m in y_p, would hide the lines with the split on). docs/kinks.md explains the line and
the split.
"""
from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cemg.analysis.envelope import envelope_spectrum  # noqa: E402
from cemg.cosim.cosim_master import run_scenario  # noqa: E402
from cemg.cosim.scenario import parse_scenario  # noqa: E402

SCENARIOS = Path(__file__).resolve().parent.parent / "study" / "scenarios"
Z_P = 19


def scenario_text(crack: int, split: bool, substeps: int, motor_substeps: int, settle: float, duration: float) -> str:
    """The shipped scenario of the crack level at "25 lb" with the GearPair's split and sub-steps set."""
    name = "default.toml" if crack == 0 else f"crack{crack}_25lb.toml"
    text = (SCENARIOS / name).read_text()
    text = re.sub(r"settle_time_s = [0-9.eE+-]+", f"settle_time_s = {settle}", text)
    text = re.sub(r"duration_s = [0-9.eE+-]+", f"duration_s = {duration}", text)
    mech = text.index("[fmus.mechanical]")
    i = text.index("parameters = {", mech) + len("parameters = {")
    text = text[:i] + f" split_at_kinks = {'true' if split else 'false'}, n_substeps = {substeps}," + text[i:]
    elec = text.index("[fmus.electrical]")
    i = text.index("parameters = {", elec) + len("parameters = {")
    return text[:i] + f" n_substeps = {motor_substeps}," + text[i:]


def run(crack=0, split=True, substeps=1, motor_substeps=1, settle=1.0, duration=4.0):
    """(wall time s, results table) of one coupled run."""
    text = scenario_text(crack, split, substeps, motor_substeps, settle, duration)
    sc = parse_scenario(text, source=f"bench_kinks crack {crack}", base_dir=SCENARIOS)
    t0 = time.perf_counter()
    df = run_scenario(sc, write=False, progress=False)
    return time.perf_counter() - t0, df


def line(f, a, f0, half_width):
    """Largest amplitude within f0 +- half_width Hz."""
    sel = np.abs(f - f0) <= half_width
    return float(a[sel].max())


def frequencies(df, h=1e-5):
    """f_p, f_mesh and f_num = |1/h - N f_mesh| (Hz) of a run, h the GearPair's internal step (s)."""
    t = df["time"].to_numpy()
    f_p = (df["mechanical.theta_p"].to_numpy()[-1] - df["mechanical.theta_p"].to_numpy()[0]) / (t[-1] - t[0]) / (2 * np.pi)
    f_mesh = Z_P * f_p
    n = round(1.0 / (h * f_mesh))
    return f_p, f_mesh, abs(1.0 / h - n * f_mesh)


def spectra(df):
    t = df["time"].to_numpy()
    fs = 1.0 / (t[1] - t[0])
    out = {}
    for col in ("mechanical.y_p", "electrical.i_as"):
        x = df[col].to_numpy()
        out[col] = envelope_spectrum(x - x.mean(), fs, window="hann")
    return out


def numerical_lines(df, h_int=1e-5):
    """{signal: (amplitude at f_num, at 2 f_num)} of the y_p envelope and the i_as envelope."""
    _, _, f_num = frequencies(df, h_int)
    sp = spectra(df)
    df_bin = sp["mechanical.y_p"][0][1]
    return f_num, {k: (line(f, a, f_num, 1.5 * df_bin), line(f, a, 2 * f_num, 1.5 * df_bin)) for k, (f, a) in sp.items()}


def crack_lines(df):
    """Once-per-revolution lines: y_p envelope at k f_p (k = 1..3) and i_as envelope at k f_p."""
    f_p, _, _ = frequencies(df)
    sp = spectra(df)
    df_bin = sp["mechanical.y_p"][0][1]
    return {k: [line(f, a, j * f_p, 1.5 * df_bin) for j in (1, 2, 3)] for k, (f, a) in sp.items()}


def monolithic_reference(duration: float, refinement: int):
    """y_p (m) and i_as (A) of the default case integrated as one RK4 system at 10 us / refinement with the
    split at the kinks, at the 10 us points 10 us, 20 us, ..., duration (from the de-energised start)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from reference_models import GearParams, MotorParams, coupled_rk4, resolve_table_spec

    sc = parse_scenario((SCENARIOS / "default.toml").read_text(), source="default", base_dir=SCENARIOS)
    mech = sc.fmus["mechanical"].parameters
    gp = GearParams(T_L=mech["T_L"], w_m0=mech["w_m0"], table_path=resolve_table_spec(mech["stiffness_table"]))
    n = int(round(duration / 1e-5))
    ref = coupled_rk4(gp, MotorParams(), n * refinement, 1e-5 / refinement)
    pick = slice(refinement - 1, None, refinement)
    return {"mechanical.y_p": ref["y_p"][pick], "electrical.i_as": ref["i_as"][pick]}


def distance(df, ref):
    """RMS difference (m, A) of y_p and i_as to the reference; co-simulation row k (k >= 1) is t = k h."""
    return {k: float(np.sqrt(np.mean((df[k].to_numpy()[1:] - ref[k][:len(df) - 1]) ** 2))) for k in ref}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=4.0, help="logged time, s")
    ap.add_argument("--settle", type=float, default=1.0, help="settling time before logging, s")
    ap.add_argument("--cracks", default="20,40,60", help="crack levels for the crack lines, %%")
    ap.add_argument("--substeps", default="1,4", help="GearPair n_substeps for the numerical line")
    ap.add_argument("--reference-refinement", type=int, default=8, help="steps of the reference per 10 us")
    ap.add_argument("--repeat", type=int, default=3, help="alternated off/on runs for the wall time")
    args = ap.parse_args(argv)
    subs = [int(s) for s in args.substeps.split(",")]
    cracks = [int(c) for c in args.cracks.split(",")]
    kw = dict(settle=args.settle, duration=args.duration)

    print(f"{args.duration} s logged after {args.settle} s, h = 10 us, '25 lb'")
    print("\nnumerical line, healthy (envelope amplitudes; y_p in m, i_as in A; wall time of the run)")
    print(f"{'n_substeps':>10} {'split':>5} {'f_num Hz':>9} {'y_p @f':>10} {'y_p @2f':>10} {'i_as @f':>10} "
          f"{'i_as @2f':>10} {'wall s':>7}")
    runs = {}
    for n in subs:
        for split in (False, True):
            wall, df = run(0, split, n, **kw)
            runs[(0, split, n)] = (wall, df)
            f_num, lines = numerical_lines(df, 1e-5 / n)
            (y1, y2), (i1, i2) = lines["mechanical.y_p"], lines["electrical.i_as"]
            print(f"{n:>10} {'on' if split else 'off':>5} {f_num:9.3f} {y1:10.3e} {y2:10.3e} {i1:10.3e} {i2:10.3e} "
                  f"{wall:7.1f}")

    print(f"\nconvergence at 10 us: RMS distance over the first 0.5 s to the monolithic RK4 reference at "
          f"10 us / {args.reference_refinement} (split on)")
    t0 = time.perf_counter()
    ref = monolithic_reference(0.5, args.reference_refinement)
    wall_ref = time.perf_counter() - t0
    for split in (False, True):
        d = distance(run(0, split, 1, settle=0.0, duration=0.5)[1], ref)
        print(f"  split {'on ' if split else 'off'}: y_p {d['mechanical.y_p']:.3e} m, i_as {d['electrical.i_as']:.3e} A")
    print(f"  (reference: {wall_ref:.1f} s)")

    print("\ncrack lines (envelope at f_p, 2 f_p, 3 f_p) with the split off / on, and the change")
    for c in cracks:
        res = {}
        for split in (False, True):
            key = (c, split, 1)
            if key not in runs:
                runs[key] = run(c, split, 1, **kw)
            res[split] = crack_lines(runs[key][1])
        for sig in ("mechanical.y_p", "electrical.i_as"):
            off, on = np.array(res[False][sig]), np.array(res[True][sig])
            change = np.abs(on / off - 1.0) * 100
            print(f"  crack {c:2d} % {sig:16s} off {' '.join(f'{v:.3e}' for v in off)}  on "
                  f"{' '.join(f'{v:.3e}' for v in on)}  change % {' '.join(f'{v:.2f}' for v in change)}")

    print(f"\nwall time of the healthy coupled run ({args.settle} + {args.duration} s), split off / on alternated "
          f"{args.repeat} times on this machine")
    walls = {False: [], True: []}
    for _ in range(args.repeat):
        for split in (False, True):
            walls[split].append(run(0, split, 1, **kw)[0])
    for split in (False, True):
        print(f"  split {'on ' if split else 'off'}: {' '.join(f'{w:.2f}' for w in walls[split])} s, best "
              f"{min(walls[split]):.2f} s")
    print(f"  best on / best off: {min(walls[True]) / min(walls[False]):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
