"""Benchmark: the default job's co-simulation (1 s settling + 4 s logged = 500,000 communication steps
of 10 us, both FMUs, the default scenario's 13 variables logged at every step of the 4 s) on one core
(the process pins itself to ``--cpu``, as ``taskset -c 0`` does), with the project's master (compiled
loop and Python reference loop, Gauss-Seidel as shipped, and the compiled loop in Jacobi with zoh) beside the
bare loop that only calls fmi2DoStep (``bench/bare_loop.py``, in C and in Python) and libcosim
(libcosimpy) running the same two FMUs with the same parameters and connections, in the same run.

    python bench/bench_coupled.py [--settle 1.0] [--duration 4.0] [--cpu 0] [--repeat 2]

Prints the wall and CPU time of each (the master's includes its set-up: what ``cemg run`` waits for), per
simulated second, its ratio to the bare C loop (the ratios move less than the absolute times on a
shared machine), and how far apart the results are (libcosim's fixed-step algorithm steps every FMU on
the values of the previous communication point, which is the master's Jacobi with zoh; Gauss-Seidel differs from
both by O(h)).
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

from bare_loop import bare_compiled, bare_python, clock  # noqa: E402
from cemg.fmus import builder as fmu_build  # noqa: E402
from cemg.cosim.cosim_master import run_scenario  # noqa: E402
from cemg.cosim.scenario import parse_scenario  # noqa: E402

DEFAULT = Path(__file__).resolve().parent.parent / "study" / "scenarios" / "default.toml"
H_NS = 10_000  # 10 us


TARGET_S_PER_S = 0.35  # issue 12: the default job's co-simulation at most 0.35 s wall per simulated second


def scenario(settle: float, duration: float, algorithm: str = "gauss-seidel", loop: str = "compiled",
             coupling: str | None = None):
    """The default scenario with these windows (s), algorithm and loop; ``coupling`` None: the default's."""
    text = DEFAULT.read_text()
    sim = tomllib.loads(text)["simulation"]
    for old, new in ((f"settle_time_s = {sim['settle_time_s']}", f"settle_time_s = {settle}"),
                     (f"duration_s = {sim['duration_s']}", f"duration_s = {duration}"),
                     ('algorithm = "gauss-seidel"', f'algorithm = "{algorithm}"\nloop = "{loop}"' +
                      ("" if coupling is None else f'\ncoupling = "{coupling}"'))):
        assert old in text, old
        text = text.replace(old, new)
    return parse_scenario(text, source=f"bench ({algorithm}, {loop} loop)", base_dir=DEFAULT.parent)


def master_run(settle: float, duration: float, algorithm: str, loop: str, coupling: str | None = None):
    sc = scenario(settle, duration, algorithm, loop, coupling)
    t0 = clock()
    df = run_scenario(sc, write=False, progress=False)
    return clock() - t0, df, sc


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
    t0 = clock()
    if not ex.simulate_until(n * H_NS):
        raise RuntimeError("libcosim: simulate_until failed")
    wall = clock() - t0
    setup = t0[0] - t_setup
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
    p.add_argument("--settle", type=float, default=1.0, help="simulated settling seconds, not logged (default 1)")
    p.add_argument("--duration", type=float, default=4.0, help="simulated logged seconds (default 4)")
    p.add_argument("--cpu", type=int, default=0, help="the one core to run on (default 0)")
    p.add_argument("--repeat", type=int, default=2,
                   help="runs of the compiled master and the bare C loop, interleaved; the minimum of each (default 2)")
    args = p.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})

    for name in fmu_build.MODELS:
        fmu_build.ensure_fmu(name)
    simulated = args.settle + args.duration
    n = int(round(simulated / 1e-5))
    print(f"coupled co-simulation: {args.settle:g} s settling + {args.duration:g} s logged = {n} steps of 10 us, "
          f"InductionMotor + GearPair, one core (cpu {args.cpu}); load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    master_run(0.0, 0.05, "gauss-seidel", "compiled")    # warm-up (FMU extraction, imports, the compiled loop)
    w_gs = w_bare = np.full(2, np.inf)  # [wall, CPU] s
    for _ in range(args.repeat):  # the shipped master and its reference, interleaved; the least disturbed run
        wall, df_gs, sc = master_run(args.settle, args.duration, "gauss-seidel", "compiled")
        w_gs = np.minimum(w_gs, wall)
        w_bare = np.minimum(w_bare, bare_compiled(sc, n))
    w_py, df_py, _ = master_run(args.settle, args.duration, "gauss-seidel", "python")
    # libcosim holds each value as received: the master's Jacobi with zoh is the same scheme
    w_j, df_j, _ = master_run(args.settle, args.duration, "jacobi", "compiled", "zoh")
    same = all(np.array_equal(df_gs[c].to_numpy(), df_py[c].to_numpy()) for c in df_gs.columns)
    w_bare_py = bare_python(sc, n)
    print(f"  logged at every step of the {args.duration:g} s: {len(sc.log)} variables ({', '.join(sc.log)})")
    rows = [("bare fmi2DoStep loop, C (reference)", w_bare), ("bare fmi2DoStep loop, Python ctypes", w_bare_py),
            ("cemg master, compiled loop, Gauss-Seidel", w_gs), ("cemg master, Python loop, Gauss-Seidel", w_py),
            ("cemg master, compiled loop, Jacobi zoh", w_j)]
    try:
        w_lc, setup_lc, fetch_lc, lc = libcosim_run(simulated, sc)
        rows.append((f"libcosim {_libcosim_version()} (fixed step)", w_lc))
    except Exception as exc:  # libcosimpy is an optional (test) dependency
        lc = None
        print(f"  libcosim: not run ({exc})")
    print("  wall: elapsed time; CPU: the time the process ran (on a shared machine the wall time also counts "
          "the time other processes held the core)")
    print(f"  {'':44s} {'wall (s)':>9s} {'CPU (s)':>8s} {'wall/simulated':>15s} {'CPU/simulated':>14s} "
          f"{'CPU us/step':>12s} {'wall/bare C':>12s} {'CPU/bare C':>11s}")
    for name, (wall, cpu) in rows:
        print(f"  {name:44s} {wall:9.2f} {cpu:8.2f} {wall / simulated:15.3f} {cpu / simulated:14.3f} "
              f"{cpu / n * 1e6:12.2f} {wall / w_bare[0]:12.2f} {cpu / w_bare[1]:11.2f}")
    print(f"  compiled and Python loop results bit-identical: {same}")
    if lc is not None:
        print(f"  (libcosim set-up {setup_lc:.2f} s and sample retrieval {fetch_lc:.2f} s not included)")
        k0 = sc.n_settle  # libcosim's sample k is at t = k h; the master's row k at t = (n_settle + k) h
        for col in ("mechanical.w_m", "mechanical.y_p", "electrical.i_as"):
            t_lc, v_lc = lc[col]
            m = min(len(v_lc) - k0, len(df_j))
            ok = np.allclose(t_lc[k0:k0 + m], df_j["time"].to_numpy()[:m], atol=1e-9)
            ref = df_j[col].to_numpy()[:m]
            d_j = np.sqrt(np.mean((v_lc[k0:k0 + m] - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
            d_gs = np.sqrt(np.mean((df_gs[col].to_numpy()[:m] - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
            print(f"  {col:18s}: RMS(libcosim - master Jacobi)/RMS {d_j:.1e}, RMS(Gauss-Seidel - Jacobi)/RMS "
                  f"{d_gs:.1e}{'' if ok else ' (time grids differ)'}")
    rate = w_gs / simulated
    print(f"  shipped master (compiled, Gauss-Seidel) per simulated s: wall {rate[0]:.3f} s "
          f"({'PASS' if rate[0] <= TARGET_S_PER_S else 'FAIL'}), CPU {rate[1]:.3f} s "
          f"({'PASS' if rate[1] <= TARGET_S_PER_S else 'FAIL'}); target <= {TARGET_S_PER_S} s; master / bare C loop: "
          f"wall {w_gs[0] / w_bare[0]:.2f}, CPU {w_gs[1] / w_bare[1]:.2f}; Python loop / compiled loop: wall "
          f"{w_py[0] / w_gs[0]:.2f}, CPU {w_py[1] / w_gs[1]:.2f}")
    return 0


def _libcosim_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return "libcosimpy " + version("libcosimpy")
    except PackageNotFoundError:
        return ""


if __name__ == "__main__":
    sys.exit(main())
