"""Benchmark: the master's own overhead per communication step (two FMUs, two connections, the default
job's 13 logged variables), its compiled loop and its Python reference loop beside the bare loop that only
calls fmi2DoStep (``bench/bare_loop.py``), fmpy's high-level FMU2Slave calls and libcosim (libcosimpy),
each in its own process pinned to one core with ``taskset -c 0``, in one run.

    python bench/bench_master.py [--steps 100000] [--repeat 3]

overhead per step = wall time per step - wall time per step of the bare doStep loop in C (the FMUs'
own work plus one C call each). The set-up of a run (FMU extraction, instantiation, initialisation) is
not counted: a master's (and libcosim's) time per step is the difference between a run of ``--steps``
steps and one of 2000, over the difference of their lengths. Each figure is the minimum over ``--repeat`` runs (the machine is shared:
the minimum is the run least disturbed), and the ratios to the bare loop are printed as well, since
they move less with the load than the absolute times. The FMUs' compute time is also estimated by
running the compiled master with ``n_substeps = 2`` in both FMUs: the difference is one more internal
RK4 step of each FMU, i.e. what they compute per communication step.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from bare_loop import clock  # noqa: E402

DEFAULT = ROOT / "study" / "scenarios" / "default.toml"
LOGGED = __import__("tomllib").loads(DEFAULT.read_text())["log"]["variables"]  # the default job's 13
H = 1e-5
SHORT = 2000  # steps of the short run whose wall time (the set-up) is subtracted
TARGET_OVERHEAD_S = 0.5e-6  # issue 12: at most 0.5 us per step for 2 FMUs, 2 connections, 13 logged variables


def scenario_text(steps: int, substeps: int = 1, loop: str = "compiled") -> str:
    return f"""
[simulation]
step_s = {H}
duration_s = {steps * H!r}
order = ["mechanical", "electrical"]
loop = "{loop}"
[fmus.mechanical]
fmu = "GearPair"
parameters = {{ n_substeps = {substeps} }}
[fmus.electrical]
fmu = "InductionMotor"
parameters = {{ n_substeps = {substeps} }}
[connections]
"mechanical.T_e" = "electrical.T_e"
"electrical.w_m" = "mechanical.w_m"
[log]
variables = {json.dumps(LOGGED)}
"""


def measure_master(steps: int, substeps: int, loop: str) -> float:
    """Per step, without the set-up (FMU extraction, instantiation, initialisation): the difference of a
    run of ``steps`` and one of SHORT steps, over the difference of their lengths."""
    from cemg.cosim.cosim_master import run_scenario
    from cemg.cosim.scenario import parse_scenario

    def wall(n):
        sc = parse_scenario(scenario_text(n, substeps, loop), source="bench_master.toml")
        t = clock()
        run_scenario(sc, progress=False, write=False)
        return clock() - t

    wall(SHORT)  # warm-up (imports, FMU extraction caches)
    short = wall(SHORT)
    return (wall(steps) - short) / (steps - SHORT)


def measure_interleaved(steps: int, repeat: int) -> dict:
    from bare_loop import stepping_interleaved

    from cemg.cosim.scenario import parse_scenario

    sc = parse_scenario(scenario_text(steps), source="bench_interleaved.toml")
    return stepping_interleaved(sc, steps - steps % 2500 or 2500, repeat)


def measure_bare(steps: int, loop: str) -> float:
    from bare_loop import bare_compiled, bare_python

    from cemg.cosim.scenario import parse_scenario

    sc = parse_scenario(scenario_text(steps), source="bench_bare.toml")
    bare = bare_compiled if loop == "compiled" else bare_python
    bare(sc, 1000)  # warm-up
    return bare(sc, steps) / steps


def measure_fmpy_high_level(steps: int) -> float:
    """The textbook fmpy loop: FMU2Slave.doStep / getReal / setReal (new ctypes arrays every call)."""
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from cemg.fmus.builder import ensure_fmu

    units = {}
    for alias, name in (("mechanical", "GearPair"), ("electrical", "InductionMotor")):
        path = ensure_fmu(name)
        md = read_model_description(str(path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=alias)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        units[alias] = (fmu, {v.name: v.valueReference for v in md.modelVariables})
    mech, mvr = units["mechanical"]
    elec, evr = units["electrical"]
    m_out = [mvr["w_m"]] + [mvr[q.split(".")[1]] for q in LOGGED if q.startswith("mechanical.") and q != "mechanical.w_m"]
    e_out = [evr["T_e"]] + [evr[q.split(".")[1]] for q in LOGGED if q.startswith("electrical.") and q != "electrical.T_e"]
    log = np.empty((steps, len(m_out) + len(e_out)))
    t0 = clock()
    for n in range(steps):
        t = n * H
        mech.doStep(t, H)
        mv = mech.getReal(m_out)
        elec.setReal([evr["w_m"]], [mv[0]])
        elec.doStep(t, H)
        ev = elec.getReal(e_out)
        mech.setReal([mvr["T_e"]], [ev[0]])
        log[n, : len(mv)] = mv
        log[n, len(mv):] = ev
    dt = (clock() - t0) / steps
    for fmu, _ in units.values():
        fmu.terminate()
        fmu.freeInstance()
    return dt


def measure_libcosim(steps: int) -> float:
    """Per step, without set-up, as measure_master: stepping plus the retrieval of the logged samples."""
    from libcosim_runner import run_libcosim

    from cemg.fmus.builder import ensure_fmu

    fmus = {"mechanical": ensure_fmu("GearPair"), "electrical": ensure_fmu("InductionMotor")}
    conns = [("electrical.T_e", "mechanical.T_e"), ("mechanical.w_m", "electrical.w_m")]

    def wall(n):
        t = clock()
        run_libcosim(fmus, {}, conns, LOGGED, H, n)
        return clock() - t

    wall(SHORT)
    short = wall(SHORT)
    return (wall(steps) - short) / (steps - SHORT)


MODES = {  # mode -> (label, what it runs)
    "bare_c": ("bare fmi2DoStep loop, C (reference)", lambda n: measure_bare(n, "compiled")),
    "bare_py": ("bare fmi2DoStep loop, Python ctypes", lambda n: measure_bare(n, "python")),
    "master": ("cemg master, compiled loop (default)", lambda n: measure_master(n, 1, "compiled")),
    "master_py": ("cemg master, Python loop (reference)", lambda n: measure_master(n, 1, "python")),
    "fmpy": ("fmpy FMU2Slave high-level", measure_fmpy_high_level),
    "libcosim": ("libcosim (libcosimpy, time-series observer)", measure_libcosim),
    "master2": ("", lambda n: measure_master(n, 2, "compiled")),
}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--repeat", type=int, default=3, help="runs of each measurement; the minimum is reported")
    p.add_argument("--mode", choices=[*MODES, "interleaved"], help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.mode == "interleaved":
        print(json.dumps(measure_interleaved(args.steps, args.repeat)))
        return
    if args.mode:
        print(json.dumps({"per_step_s": list(MODES[args.mode][1](args.steps))}))
        return
    import os

    import numpy as np

    from cemg.cosim.stepper import library
    from cemg.fmus.builder import ensure_fmu

    ensure_fmu("GearPair"), ensure_fmu("InductionMotor"), library()
    res = {mode: [] for mode in MODES}
    for _ in range(args.repeat):  # interleaved, so that a burst of load hits every mode alike
        for mode in MODES:
            out = subprocess.run(["taskset", "-c", "0", sys.executable, __file__, "--mode", mode, "--steps",
                                  str(args.steps)], capture_output=True, text=True, check=True)
            res[mode].append(json.loads(out.stdout.strip().splitlines()[-1])["per_step_s"])
    best = {mode: np.min(v, axis=0) * 1e6 for mode, v in res.items()}  # [wall, CPU] us per step
    bare = best["bare_c"]
    print(f"steps per run: {args.steps}, two FMUs, two connections, {len(LOGGED)} logged variables, "
          f"each measurement in its own process pinned to core 0 (taskset -c 0), minimum of {args.repeat} runs; "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("wall: elapsed time; CPU: the time the process ran (on a shared machine the wall time also counts the "
          "time other processes held the core)")
    compute = best["master2"] - best["master"]
    print(f"FMU compute per step (both FMUs, from n_substeps 2 - 1, compiled master): wall {compute[0]:.2f} us, "
          f"CPU {compute[1]:.2f} us")
    print(f"{'us per step':46s} {'wall':>7s} {'CPU':>7s} {'overhead wall':>14s} {'overhead CPU':>13s} "
          f"{'wall/bare C':>12s} {'CPU/bare C':>11s}")
    for mode, (label, _) in MODES.items():
        if label:
            b, o = best[mode], best[mode] - bare
            print(f"{label:46s} {b[0]:7.2f} {b[1]:7.2f} {o[0]:14.2f} {o[1]:13.2f} {b[0] / bare[0]:12.2f} "
                  f"{b[1] / bare[1]:11.2f}")
    target = TARGET_OVERHEAD_S * 1e6

    def verdict(x):
        return "PASS" if x <= target else "FAIL"

    over = best["master"] - bare
    print(f"master overhead (compiled loop - bare C loop): wall {over[0]:.2f} ({verdict(over[0])}), CPU {over[1]:.2f} "
          f"us/step ({verdict(over[1])}); target <= {target:.1f} us/step; Python loop / compiled loop: wall "
          f"{best['master_py'][0] / best['master'][0]:.2f}, CPU {best['master_py'][1] / best['master'][1]:.2f}")
    # the same comparison within one process on one set of FMUs, the loops interleaved block after block
    # of runs (a burst of load from other processes hits all three alike): the stepping alone
    repeat = max(args.repeat, 5)
    out = subprocess.run(["taskset", "-c", "0", sys.executable, __file__, "--mode", "interleaved", "--steps",
                          str(args.steps), "--repeat", str(repeat)], capture_output=True, text=True, check=True)
    inter = {k: np.array(v) * 1e6 for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}
    for i, what in enumerate(("wall", "CPU")):
        o = inter["master"][i] - inter["bare_c"][i]
        print(f"one process, interleaved, stepping only ({what}, min of {repeat}): bare C {inter['bare_c'][i]:.2f}, "
              f"compiled {inter['master'][i]:.2f}, Python {inter['master_py'][i]:.2f} us/step; overhead compiled "
              f"{o:.2f} us/step ({verdict(o)}), Python {inter['master_py'][i] - inter['bare_c'][i]:.2f} us/step")


if __name__ == "__main__":
    main()
