"""Benchmark: the coupling schemes of the master (``docs/coupling.md``) on the default scenario at its step of
10 us against the same scenario at 1.25 us (Gauss-Seidel, zoh and extrapolating at order 2), in one run.

    python bench/bench_coupling.py [--settle 1.0] [--duration 0.2] [--repeat 3]

(1 s settling, as the default scenario: the motor's switch-on transient is over, and T_e's fluctuation is
the mesh ripple; about 3 minutes on one core.)

For each scheme it prints the error of y_p and of T_e in % of the reference's fluctuating RMS (the RMS of
the signal less its mean over the logged window), the difference taken at the 10 us points (every 8th
reference row), against two references at 1.25 us: zoh Gauss-Seidel (the former default, whose own first-order
error is an eighth of its error at 10 us) and Gauss-Seidel extrapolating at order 2; the wall and CPU time
per simulated second (compiled loop, the best of ``--repeat``, the schemes run in turn) and their ratio to
the former default (zoh Gauss-Seidel at 10 us; the default is now extrapolation at order 2); and the run's
own coupling-error estimate (metadata ``coupling_error`` of the connection to mechanical.T_e, in N.m).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import parse_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "study" / "scenarios" / "default.toml"
SCHEMES = [("zoh", "gauss-seidel", None), ("zoh", "jacobi", None)] + [
    ("extrapolate", alg, order) for alg in ("gauss-seidel", "jacobi") for order in (0, 1, 2)]
SIGNALS = ("mechanical.y_p", "electrical.T_e")


def text(settle: float, duration: float, step: float, coupling: str, algorithm: str, order) -> str:
    t = SCENARIO.read_text()
    for old, new in (("settle_time_s = 1.0", f"settle_time_s = {settle!r}"),
                     ("duration_s = 4.0", f"duration_s = {duration!r}"), ("step_s = 1e-5", f"step_s = {step!r}"),
                     ('algorithm = "gauss-seidel"', f'algorithm = "{algorithm}"\ncoupling = "{coupling}"' +
                      (f"\nextrapolation_order = {order}" if order is not None else ""))):
        if old not in t:
            sys.exit(f"{SCENARIO}: the benchmark expects the line {old!r}")
        t = t.replace(old, new)
    return t


def run(t: str):
    """The results of one run, its wall and CPU time (s; the CPU time of this process, which other processes on
    a shared machine disturb less than the wall time)."""
    w, c = time.perf_counter(), time.process_time()
    df = run_scenario(parse_scenario(t, base_dir=SCENARIO.parent), write=False, progress=False)
    return df, time.perf_counter() - w, time.process_time() - c


def errors(df, ref) -> list:
    """Per signal, the RMS of df - ref in % of ref's fluctuating RMS."""
    np.testing.assert_allclose(df["time"].to_numpy(), ref["time"].to_numpy(), rtol=0, atol=1e-12)
    out = []
    for s in SIGNALS:
        r, x = ref[s].to_numpy(), df[s].to_numpy()
        out.append(100 * np.sqrt(np.mean((x - r) ** 2)) / np.sqrt(np.mean((r - r.mean()) ** 2)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settle", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=0.2)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    refs = {}
    for name, coupling, order in (("zoh", "zoh", None), ("order 2", "extrapolate", 2)):
        df, wall, _ = run(text(a.settle, a.duration, 1.25e-6, coupling, "gauss-seidel", order))
        refs[name] = df.iloc[::8]
        print(f"reference {name}: Gauss-Seidel at 1.25 us, {a.settle} s settling + {a.duration} s logged "
              f"({wall:.1f} s wall)")
    own = errors(refs["zoh"], refs["order 2"])
    print(f"the zoh reference's own error against the order-2 one: y_p {own[0]:.3f} %, T_e {own[1]:.3f} % "
          f"(first order: an eighth of zoh's at 10 us)")
    texts = [text(a.settle, a.duration, 1e-5, *scheme) for scheme in SCHEMES]
    best, results = [[np.inf, np.inf] for _ in SCHEMES], [None] * len(SCHEMES)
    for _ in range(a.repeat):  # the schemes in turn, so that a busy spell of the machine hits each alike
        for i, t in enumerate(texts):
            results[i], wall, cpu = run(t)
            best[i] = [min(best[i][0], wall), min(best[i][1], cpu)]
    sim_s = a.settle + a.duration
    print(f"error in % of the reference's fluctuating RMS, against the zoh | order-2 reference; wall and CPU "
          f"time per simulated second (compiled loop, best of {a.repeat}) and their ratio to zoh Gauss-Seidel; "
          f"the run's estimate of T_e's coupling error")
    print(f"{'scheme (10 us)':<32}{'y_p zoh':>9}{'T_e zoh':>9}{'y_p o2':>9}{'T_e o2':>9}{'wall s':>8}{'x':>6}"
          f"{'CPU s':>8}{'x':>6}{'est. T_e N.m':>14}")
    today = [b / sim_s for b in best[0]]
    for (coupling, alg, order), df, b in zip(SCHEMES, results, best):
        errs = errors(df, refs["zoh"]) + errors(df, refs["order 2"])
        wall, cpu = (x / sim_s for x in b)
        est = {e["target"]: e["rms_error"] for e in df.attrs["metadata"]["coupling_error"]}["mechanical.T_e"]
        name = f"{coupling}{'' if order is None else f' order {order}'} {alg}"
        print(f"{name:<32}" + "".join(f"{e:>9.3f}" for e in errs) +
              f"{wall:>8.2f}{wall / today[0]:>6.2f}{cpu:>8.2f}{cpu / today[1]:>6.2f}{est:>14.2e}")


if __name__ == "__main__":
    main()
