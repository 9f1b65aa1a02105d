"""Benchmark: what a supervised run costs (``run_scenario(isolate=True)``, ``cemg simulate``'s default) against
an unsupervised one, on the default job (``DEFAULT_CASE`` of ``study/default_job.py``: 1 s settling + 4 s
logged, both FMUs, 13 variables), the two alternated so that a change of the machine's load hits both.

    python bench/bench_isolate.py [--repeat 3] [--duration 4.0] [--settle 1.0] [--no-cli] [--job-repeat 2]

Prints per run the wall time of each, side by side, and their ratio (target: at most 1.10), checks that the
two results are the same bits. In one process (``run_scenario``) the first supervised run starts its child
cold, the later ones are forked by the same warm child (``cemg.cosim.isolate``); from the command line
(``cemg simulate default`` against ``--no-isolate``, each a new process) every run starts its child, side by
side with the command's own imports; and the default job itself, ``cemg run`` (the simulation and its
analysis) against ``cemg run --no-isolate``. Then the fixed costs: the ways the rows can cross back (the results
file decoded, pickled, mapped), the child's start-up measured alone (a Python interpreter importing what the
child imports: wall and CPU; paid once per process since the child forks each run) and, per step, the compiled loop's wall-clock bound
(``SLICE_S``: a monotonic clock read after every step) on the plan of the default scenario, the stepping
alone, with and without the bound, interleaved.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bare_loop import clock, started_units  # noqa: E402
from cemg.cosim import cosim_master as cm  # noqa: E402
from cemg.cosim.cosim_master import run_scenario  # noqa: E402
from cemg.study.default_job import DEFAULT_CASE  # noqa: E402

TARGET_RATIO = 1.10  # the supervised run at most 10 % more wall time than the unsupervised one


def child_start_up_s() -> tuple:
    """(wall, CPU) seconds of a Python interpreter importing what the child imports before its job (the
    master, fmpy, tqdm): what a supervised run without a warm spare waits for before its child loads an FMU,
    and the CPU time a spare takes while it imports (on a machine whose every core is busy, from the runs)."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import cemg.cosim.cosim_master, fmpy.fmi2, fmpy.fmi3, fmpy.simulation, "
                    "tqdm.auto"], check=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def slice_cost_per_step(sc, n_steps: int = 100_000, repeat: int = 3, block: int = 2500) -> dict:
    """Minimum [wall, CPU] seconds per step of the default scenario's compiled plan, with the wall-clock
    bound of SLICE_S and without it (slice_s = 0), interleaved on one set of started FMUs."""
    with started_units(sc) as units:
        plan = cm._make_plan(sc, units, None, None, "compiled")
        log = np.zeros((block, len(plan.columns)))
        row = 8 * log.shape[1]
        best = {0.0: np.full(2, np.inf), cm.SLICE_S: np.full(2, np.inf)}
        n0 = 0
        for _ in range(repeat):
            for slice_s in best:
                t = clock()
                a = n0
                while a < n0 + n_steps:
                    a = cm._run_steps(plan, sc.algorithm, sc.start_time_s, sc.step_s, a,
                                      min(a + block, n0 + n_steps), log.ctypes.data, row, slice_s)
                best[slice_s] = np.minimum(best[slice_s], (clock() - t) / n_steps)
                n0 += n_steps
    return best


def hand_back_s(path: Path, repeat: int = 3) -> tuple:
    """Best-of wall seconds of three ways a supervised run's rows can reach the caller: the results file
    decoded (``read_results``, what run_isolated did first), the rows pickled and loaded (what it did next)
    and the rows mapped from a file the child wrote them into (``_SharedFrame``, what it does now; the child
    writes the rows there as they come, so only the mapping counts here)."""
    import pickle

    from cemg.cosim.isolate import _SharedFrame
    from cemg.cosim.results import read_results

    best = {"decode": np.inf, "pickle": np.inf, "map": np.inf}
    df, _ = read_results(path)
    folder = path.parent / "shared_frame"
    folder.mkdir(exist_ok=True)
    cols = _SharedFrame.columns_of(folder, list(df.columns), [df[c].dtype for c in df.columns], len(df))
    for c in df.columns:
        cols[c][:] = df[c].to_numpy()
    del cols
    for _ in range(repeat):
        t = time.perf_counter()
        read_results(path)
        best["decode"] = min(best["decode"], time.perf_counter() - t)
        t = time.perf_counter()
        pickle.loads(pickle.dumps(df, protocol=pickle.HIGHEST_PROTOCOL))
        best["pickle"] = min(best["pickle"], time.perf_counter() - t)
        t = time.perf_counter()
        mapped = _SharedFrame.frame_of(folder, len(df))
        best["map"] = min(best["map"], time.perf_counter() - t)
    assert all(np.array_equal(mapped[c].to_numpy(), df[c].to_numpy()) for c in df.columns)
    return best["decode"], best["pickle"], best["map"]


def _alternated(label: str, repeat: int, command) -> list:
    """(unsupervised, supervised) wall seconds of ``command(isolate)`` (a command line), alternated so that a
    change of the machine's load hits both, each a new process; prints each run's pair and ratio."""
    out = []
    for r in range(repeat):
        times = {}
        for isolate in ((False, True) if r % 2 == 0 else (True, False)):
            t = time.perf_counter()
            subprocess.run(command(isolate) + ([] if isolate else ["--no-isolate"]), check=True,
                           stdout=subprocess.DEVNULL)
            times[isolate] = time.perf_counter() - t
        out.append((times[False], times[True]))
        print(f"{label} {r + 1}: --no-isolate {times[False]:6.2f} s   supervised {times[True]:6.2f} s   "
              f"ratio {times[True] / times[False]:5.3f}")
    return out


def cli_runs(repeat: int, folder: Path) -> list:
    """(unsupervised, supervised) wall seconds of ``cemg simulate default``, alternated, each a new process."""
    return _alternated("cemg simulate", repeat, lambda isolate: [
        sys.executable, "-m", "cemg", "simulate", "default", "-o", str(folder / f"cli_{isolate}.parquet"),
        "--no-progress"])


def job_runs(repeat: int, folder: Path) -> list:
    """(unsupervised, supervised) wall seconds of the default job, ``cemg run`` (the simulation and its
    analysis; its README command) against ``cemg run --no-isolate``, alternated, each a new process."""
    # untimed first: the analysis kernels compile on a machine's first analysis (bench_first_analysis.py)
    subprocess.run([sys.executable, "-m", "cemg", "run", "--output-dir", str(folder / "job_warm"), "--no-progress",
                    "--no-isolate"], check=True, stdout=subprocess.DEVNULL)
    return _alternated("cemg run", repeat, lambda isolate: [
        sys.executable, "-m", "cemg", "run", "--output-dir", str(folder / f"job_{isolate}"), "--no-progress"])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--duration", type=float, default=None, help="logged window (s); default: the case's")
    p.add_argument("--settle", type=float, default=None, help="settling (s); default: the case's")
    p.add_argument("--no-cli", action="store_true", help="skip the command-line runs")
    p.add_argument("--job-repeat", type=int, default=2, help="runs of the default job, cemg run, each way (0: none)")
    args = p.parse_args(argv)
    kw = {k: v for k, v in (("duration_s", args.duration), ("settle_time_s", args.settle)) if v is not None}
    sc = DEFAULT_CASE.scenario(**kw)
    print(f"default job: settle {sc.settle_time_s:g} s + log {sc.duration_s:g} s, step {sc.step_s:g} s "
          f"({sc.n_settle + sc.n_log} steps), {len(sc.log)} variables logged")
    run_scenario(DEFAULT_CASE.scenario(duration_s=0.01, settle_time_s=0.0), write=False, progress=False)  # builds, warms
    rows = []
    with tempfile.TemporaryDirectory(prefix="cemg_bench_isolate_") as tmp:
        for r in range(args.repeat):
            times, frames = {}, {}
            for isolate in ((False, True) if r % 2 == 0 else (True, False)):
                t = time.perf_counter()
                frames[isolate] = run_scenario(sc, output=Path(tmp) / f"{isolate}.parquet", progress=False,
                                               isolate=isolate)
                times[isolate] = time.perf_counter() - t
            same = list(frames[False].columns) == list(frames[True].columns) and all(
                np.array_equal(frames[False][c].to_numpy(), frames[True][c].to_numpy()) for c in frames[False].columns)
            rows.append((times[False], times[True], same))
            print(f"run {r + 1}{' (cold child)' if r == 0 else ''}: unsupervised {times[False]:6.2f} s   "
                  f"supervised {times[True]:6.2f} s   ratio {times[True] / times[False]:5.3f}   same bits: {same}")
        ratio = statistics.median(b / a for a, b, _ in rows)
        print(f"run_scenario: median ratio {ratio:.3f} (target <= {TARGET_RATIO:.2f}): "
              f"{'met' if ratio <= TARGET_RATIO else 'NOT met'}; median extra wall "
              f"{statistics.median(b - a for a, b, _ in rows):.2f} s per run")
        decode, pickled, mapped = hand_back_s(Path(tmp) / "True.parquet")
        print(f"the rows handed back ({sc.n_log} rows): results file decoded {decode:.3f} s, pickled and "
              f"loaded {pickled:.3f} s, mapped from the child's file {mapped:.4f} s (best of 3)")
        if not args.no_cli:
            cli = cli_runs(args.repeat, Path(tmp))
            print(f"cemg simulate: median ratio {statistics.median(b / a for a, b in cli):.3f}, median extra wall "
                  f"{statistics.median(b - a for a, b in cli):.2f} s per run")
        if args.job_repeat:
            job = job_runs(args.job_repeat, Path(tmp))
            ratio_job = statistics.median(b / a for a, b in job)
            print(f"the default job (cemg run): median ratio {ratio_job:.3f} (target <= {TARGET_RATIO:.2f}): "
                  f"{'met' if ratio_job <= TARGET_RATIO else 'NOT met'}; median extra wall "
                  f"{statistics.median(b - a for a, b in job):.2f} s per job")
    wall, cpu = min(child_start_up_s() for _ in range(3))
    print(f"child start-up alone (an interpreter importing what the child imports): {wall:.2f} s wall, "
          f"{cpu:.2f} s CPU (best of 3)")
    cost = slice_cost_per_step(sc)
    print(f"compiled loop per step, stepping alone: without the wall-clock bound {cost[0.0][0] * 1e6:.3f} us wall "
          f"({cost[0.0][1] * 1e6:.3f} us CPU), with SLICE_S = {cm.SLICE_S:g} s {cost[cm.SLICE_S][0] * 1e6:.3f} us wall "
          f"({cost[cm.SLICE_S][1] * 1e6:.3f} us CPU)")
    return 0 if all(same for *_, same in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
