"""Benchmark: 4 s of the coupled co-simulation (400,000 communication steps of 10 us, both FMUs,
every logged variable of the default scenario recorded at every step) on one core, with the project's
fmpy master (Gauss-Seidel as shipped, and Jacobi) beside libcosim (libcosimpy) running the same two
FMUs with the same parameters and connections, in the same process and run.

    python bench/bench_coupled.py [--duration 4.0] [--cpu 0] [--against REV [--repeats 3]]

Prints the wall time of each, the real-time factor (wall / simulated), and how far apart the results
are (libcosim's fixed-step algorithm steps every FMU on the values of the previous communication point,
which is the master's Jacobi; Gauss-Seidel differs from both by O(h)).

``--against REV``: instead, the shipped run as the default job makes it (Gauss-Seidel, results file
written) with this checkout's master and with the master of git revision REV, alternately, ``--repeats``
times each in the same process, and the best and median wall time of each.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cemg.fmus import builder as fmu_build  # noqa: E402
from cemg.cosim.cosim_master import run_scenario  # noqa: E402
from cemg.cosim.scenario import parse_scenario  # noqa: E402

DEFAULT = Path(__file__).resolve().parent.parent / "study" / "scenarios" / "default.toml"
H_NS = 10_000  # 10 us


def master_run(duration: float, algorithm: str, output=None, run=None):
    text = DEFAULT.read_text()
    doc = tomllib.loads(text)
    sim = doc["simulation"]
    text = text.replace(f"settle_time_s = {sim['settle_time_s']}", "settle_time_s = 0.0")
    text = text.replace(f"duration_s = {sim['duration_s']}", f"duration_s = {duration}")
    text = text.replace('algorithm = "gauss-seidel"', f'algorithm = "{algorithm}"')
    sc = parse_scenario(text, source=f"bench ({algorithm})", base_dir=DEFAULT.parent)
    t0 = time.perf_counter()
    df = (run or run_scenario)(sc, output=output, write=output is not None, progress=False)
    return time.perf_counter() - t0, df, sc


def master_at(rev: str):
    """``run_scenario`` of the master at git revision ``rev`` (loaded beside this checkout's)."""
    import importlib.util
    import subprocess
    import tempfile

    root = Path(__file__).resolve().parent.parent
    source = subprocess.run(["git", "show", f"{rev}:cosim/cosim_master.py"], cwd=root, check=True,
                            capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / "master_at_rev.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("master_at_rev", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (its dataclasses look their module up)
    spec.loader.exec_module(module)
    return module.run_scenario


def compare(duration: float, rev: str, repeats: int) -> None:
    import tempfile

    runs = {"this checkout": run_scenario, f"master at {rev}": master_at(rev)}
    out = Path(tempfile.mkdtemp()) / "default.parquet"
    walls = {name: [] for name in runs}
    for name, run in runs.items():
        master_run(0.05, "gauss-seidel", out, run)          # warm-up
    for _ in range(repeats):
        for name, run in runs.items():
            walls[name].append(master_run(duration, "gauss-seidel", out, run)[0])
    print(f"  {duration:g} s Gauss-Seidel with its results file, {repeats} runs each, alternating:")
    for name, w in walls.items():
        print(f"  {name:28s} best {min(w):6.2f} s   median {float(np.median(w)):6.2f} s")


def libcosim_run(duration: float, sc):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    n = int(round(duration * 1e9 / H_NS))
    t_setup = time.perf_counter()
    ex = CosimExecution.from_step_size(H_NS)
    idx, refs = {}, {}
    for alias in sc.order:
        path = str(fmu_build.fmu_path(sc.fmus[alias].fmu))
        idx[alias] = ex.add_local_slave(CosimLocalSlave(path, alias))
        refs[alias] = {v.name.decode(): v.reference for v in ex.slave_variables(idx[alias])}
    for alias, spec in sc.fmus.items():
        for name, value in spec.parameters.items():
            vr = refs[alias][name]
            if isinstance(value, str):
                ok = ex.string_initial_value(idx[alias], vr, value)
            elif isinstance(value, bool):
                ok = ex.boolean_initial_value(idx[alias], vr, value)
            elif isinstance(value, int) and name in ("P", "Z_p", "Z_g", "n_substeps"):
                ok = ex.integer_initial_value(idx[alias], vr, value)
            else:
                ok = ex.real_initial_value(idx[alias], vr, float(value))
            if not ok:
                raise RuntimeError(f"libcosim: cannot set {alias}.{name} = {value!r}")
    for target, source in sc.connections:
        (sa, sv), (ta, tv) = source.split(".", 1), target.split(".", 1)
        ex.connect_real_variables(idx[sa], refs[sa][sv], idx[ta], refs[ta][tv])
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(obs)
    for q in sc.log:
        a, v = q.split(".", 1)
        obs.start_time_series(idx[a], refs[a][v], CosimVariableType.REAL)
    t0 = time.perf_counter()
    if not ex.simulate_until(n * H_NS):
        raise RuntimeError("libcosim: simulate_until failed")
    wall = time.perf_counter() - t0
    setup = t0 - t_setup
    t1 = time.perf_counter()
    data = {}
    for q in sc.log:
        a, v = q.split(".", 1)
        tp, steps, values = obs.time_series_real_samples(idx[a], refs[a][v], 0, n + 1)
        data[q] = (np.asarray(tp) * 1e-9, np.asarray(values))
    fetch = time.perf_counter() - t1
    return wall, setup, fetch, data


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=4.0, help="simulated seconds (default 4)")
    p.add_argument("--cpu", type=int, default=0, help="the one core to run on (default 0)")
    p.add_argument("--against", metavar="REV", help="compare with the master of this git revision")
    p.add_argument("--repeats", type=int, default=3, help="runs of each master with --against (default 3)")
    args = p.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    for name in fmu_build.MODELS:
        fmu_build.ensure_fmu(name)
    n = int(round(args.duration / 1e-5))
    print(f"coupled co-simulation: {args.duration:g} s simulated = {n} steps of 10 us, InductionMotor + GearPair, "
          f"one core (cpu {args.cpu})")
    if args.against:
        compare(args.duration, args.against, args.repeats)
        return 0
    master_run(0.05, "gauss-seidel")                       # warm-up (FMU extraction, imports)
    w_gs, df_gs, sc = master_run(args.duration, "gauss-seidel")
    w_j, df_j, _ = master_run(args.duration, "jacobi")
    print(f"  logged at every step: {len(sc.log)} variables ({', '.join(sc.log)})")
    rows = [("fmpy master, Gauss-Seidel (shipped)", w_gs), ("fmpy master, Jacobi", w_j)]
    try:
        w_lc, setup_lc, fetch_lc, lc = libcosim_run(args.duration, sc)
        rows.append((f"libcosim {_libcosim_version()} (fixed step)", w_lc))
    except Exception as exc:  # libcosimpy is an optional (test) dependency
        lc = None
        print(f"  libcosim: not run ({exc})")
    print(f"  {'master':40s} {'wall (s)':>9s} {'wall/simulated':>15s} {'us per step':>12s}")
    for name, wall in rows:
        print(f"  {name:40s} {wall:9.2f} {wall / args.duration:15.3f} {wall / n * 1e6:12.2f}")
    if lc is not None:
        print(f"  (libcosim set-up {setup_lc:.2f} s and sample retrieval {fetch_lc:.2f} s not included)")
        for col in ("mechanical.w_m", "mechanical.y_p", "electrical.i_as"):
            t_lc, v_lc = lc[col]
            m = min(len(v_lc), len(df_j))
            # libcosim's sample k is at t = k h, as the master's row k
            ok = np.allclose(t_lc[:m], df_j["time"].to_numpy()[:m], atol=1e-9)
            ref = df_j[col].to_numpy()[:m]
            d_j = np.sqrt(np.mean((v_lc[:m] - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
            d_gs = np.sqrt(np.mean((df_gs[col].to_numpy()[:m] - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
            print(f"  {col:18s}: RMS(libcosim - master Jacobi)/RMS {d_j:.1e}, RMS(Gauss-Seidel - Jacobi)/RMS "
                  f"{d_gs:.1e}{'' if ok else ' (time grids differ)'}")
    limit = args.duration
    verdict = "faster than real time" if w_gs <= limit else "SLOWER than real time"
    print(f"  shipped master: {w_gs:.2f} s wall for {args.duration:g} s simulated: {verdict} (limit {limit:g} s)")
    return 0


def _libcosim_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return "libcosimpy " + version("libcosimpy")
    except PackageNotFoundError:
        return ""


if __name__ == "__main__":
    sys.exit(main())
