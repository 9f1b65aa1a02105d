"""Benchmark: the reference study (the shipped sweep spec study/sweeps/reference.toml: 8 cases x 2 SNR x
2 channels x 3 seeds = 96 analyses, VMD K = 5 of 400,000 samples, 480 LE + CD) from nothing cached, on the
sweep engine, side by side in one run:

1. Dask (embedded LocalCluster, 2 worker processes) against the plain process pool (2 processes) running
   the very same task functions: the whole study, each from an empty cache; Dask's overhead in %;
2. Dask with 1 worker against 2 workers on the same (shorter, ``--scaling-duration``) spec: throughput in
   analyses per second and its ratio.

    python bench/bench_study.py [--skip-full] [--duration S] [--repeats 2] [--scaling-duration 1.0]

Each comparison runs its sides ``--repeats`` times in alternating order (A B B A ...); the verdicts are
on the fastest run of each side (on a shared machine other processes only add time), the means beside.
A short untimed sweep first fills the compiled kernels' caches (numba compiles a kernel once after its
source changed), so that the first timed side does not pay for it.

Targets (issue 13): the reference study from nothing cached at most 120 s on the 2-core machine; Dask's
overhead over the process pool at most 5 %; 2 workers at least 1.8x the throughput of 1. On a shared machine
read the ratios (both sides run in the same minutes) rather than the absolute times.
"""
import argparse
import os
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cemg.study.sweep import run_sweep  # noqa: E402
from cemg.study.sweep_spec import load_spec  # noqa: E402


def timed(spec, backend: str, workers: int, label: str) -> tuple[float, dict]:
    out = Path(tempfile.mkdtemp(prefix="cemg_bench_"))
    try:
        t = time.perf_counter()
        res = run_sweep(spec, output_dir=out, backend=backend, workers=workers, progress=False, report=False)
        wall = time.perf_counter() - t
    finally:
        shutil.rmtree(out, ignore_errors=True)
    n = res.counts["features"]["computed"]
    print(f"  {label:<28s} {wall:7.1f} s   {res.counts['runs']['computed']} runs + {n} analyses"
          f"   {n / wall:.3f} analyses/s", flush=True)
    return wall, res.counts


def alternated(sides: tuple, repeats: int, run) -> dict:
    """``run(side)`` for every side, ``repeats`` times, the order reversed every other time (A B B A ...) so
    that a drift of the machine falls on both; returns side -> the list of its results."""
    out = {side: [] for side in sides}
    for r in range(repeats):
        for side in (sides if r % 2 == 0 else sides[::-1]):
            out[side].append(run(side))
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--skip-full", action="store_true", help="only the 1-vs-2-worker comparison")
    p.add_argument("--duration", type=float, default=None,
                   help="logged s of the Dask-vs-pool comparison (default: the spec's 4 s, the reference study)")
    p.add_argument("--scaling-duration", type=float, default=1.0, help="logged s of the 1-vs-2-worker spec")
    p.add_argument("--repeats", type=int, default=2, help="runs of each side of each comparison")
    a = p.parse_args()
    # the LE estimator warns per mode that it raised min_tsep; the workers inherit this and stay quiet
    os.environ.setdefault("PYTHONWARNINGS", "ignore::RuntimeWarning")
    print(f"cores: {os.cpu_count()}, load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    spec = load_spec("reference")
    # the compiled kernels (numba, cache=True) are compiled once after a change of their source and then
    # loaded from their cache; a short sweep first, untimed, so that neither side pays the compilation
    t = time.perf_counter()
    timed(replace(spec, simulation={**spec.simulation, "duration_s": 0.5}), "pool", 2, "(warm-up, 0.5 s logged)")
    print(f"  warm-up of the compiled kernels' caches: {time.perf_counter() - t:.1f} s, not counted")
    if not a.skip_full:
        full = spec if a.duration is None else replace(spec, simulation={**spec.simulation, "duration_s": a.duration})
        print(f"reference study ({full.simulation.get('duration_s', 4.0):g} s logged) from nothing cached "
              f"(the sweep's tasks; the report is not included), {a.repeats} runs each, in the order "
              "Dask, pool, pool, Dask, ... so that a drift of the machine falls on both:")
        label = {"dask": "Dask LocalCluster, 2 workers", "pool": "process pool, 2 processes"}
        runs = alternated(("dask", "pool"), a.repeats, lambda b: timed(full, b, 2, label[b])[0])
        mean = {b: sum(v) / len(v) for b, v in runs.items()}
        best = {b: min(v) for b, v in runs.items()}
        print(f"  mean: Dask {mean['dask']:.1f} s, pool {mean['pool']:.1f} s;  "
              f"fastest: Dask {best['dask']:.1f} s, pool {best['pool']:.1f} s")
        # the verdicts on the fastest run of each side: on a shared machine other processes only ever add
        # time (the timeit module's rule); the means are printed beside them
        over = 100 * (best["dask"] / best["pool"] - 1)
        print(f"  Dask overhead over the pool (fastest runs): {over:+.1f} %  (mean: "
              f"{100 * (mean['dask'] / mean['pool'] - 1):+.1f} %; target <= 5 %) -> {'PASS' if over <= 5 else 'FAIL'}")
        if a.duration is None:
            t_dask = best["dask"]
            print(f"  reference study on Dask (fastest run): {t_dask:.1f} s  (mean {mean['dask']:.1f} s; "
                  f"target <= 120 s) -> {'PASS' if t_dask <= 120 else 'FAIL'}")
    small = replace(spec, simulation={**spec.simulation, "duration_s": a.scaling_duration})
    print(f"same spec with {a.scaling_duration:g} s logged, 1 against 2 Dask workers, {a.repeats} runs each "
          "(order 1, 2, 2, 1, ...):")
    def rate(n):
        wall, counts = timed(small, "dask", n, f"Dask LocalCluster, {n} worker{'s' if n > 1 else ''}")
        return counts["features"]["computed"] / wall

    rate = alternated((1, 2), a.repeats, rate)
    ratio = max(rate[2]) / max(rate[1])
    mean_ratio = (sum(rate[2]) / len(rate[2])) / (sum(rate[1]) / len(rate[1]))
    print(f"  throughput 2 workers / 1 worker (fastest runs): {ratio:.2f}x  (mean: {mean_ratio:.2f}x; "
          f"target >= 1.8x) -> {'PASS' if ratio >= 1.8 else 'FAIL'}")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
