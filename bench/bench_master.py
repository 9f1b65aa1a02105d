"""Benchmark: the master's own overhead per communication step (two FMUs, two connections, ten logged
variables), beside fmpy's high-level FMU2Slave calls and beside libcosim (libcosimpy), each pinned to
one core with ``taskset -c 0``, in one run.

    python bench/bench_master.py [--steps 100000]

overhead per step = wall time per step - time the FMUs themselves compute per step. The FMUs' compute
time is measured by running the same master with ``n_substeps = 2`` in both FMUs: the difference is one
more internal RK4 step of each FMU, i.e. exactly what they compute per communication step.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

LOGGED = ["mechanical.y_p", "mechanical.a_yp", "mechanical.theta_p", "mechanical.w_p", "mechanical.N_mesh",
          "mechanical.w_m", "electrical.T_e", "electrical.i_as", "electrical.i_bs", "electrical.i_cs"]
H = 1e-5


def scenario_text(steps: int, substeps: int = 1) -> str:
    return f"""
[simulation]
step_s = {H}
duration_s = {steps * H!r}
order = ["mechanical", "electrical"]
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


def measure_master(steps: int, substeps: int) -> float:
    from cemg.cosim.cosim_master import run_scenario
    from cemg.cosim.scenario import parse_scenario

    sc = parse_scenario(scenario_text(steps, substeps), source="bench_master.toml")
    run_scenario(parse_scenario(scenario_text(1000, substeps), source="warmup.toml"), progress=False, write=False)
    t = time.perf_counter()
    run_scenario(sc, progress=False, write=False)
    return (time.perf_counter() - t) / steps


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
    t0 = time.perf_counter()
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
    dt = (time.perf_counter() - t0) / steps
    for fmu, _ in units.values():
        fmu.terminate()
        fmu.freeInstance()
    return dt


def measure_libcosim(steps: int) -> float:
    from libcosim_runner import run_libcosim

    from cemg.fmus.builder import ensure_fmu

    fmus = {"mechanical": ensure_fmu("GearPair"), "electrical": ensure_fmu("InductionMotor")}
    conns = [("electrical.T_e", "mechanical.T_e"), ("mechanical.w_m", "electrical.w_m")]
    t = time.perf_counter()
    run_libcosim(fmus, {}, conns, LOGGED, H, steps)
    return (time.perf_counter() - t) / steps


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--mode", choices=["master", "master2", "fmpy", "libcosim"], help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.mode:
        fn = {"master": lambda: measure_master(args.steps, 1), "master2": lambda: measure_master(args.steps, 2),
              "fmpy": lambda: measure_fmpy_high_level(args.steps), "libcosim": lambda: measure_libcosim(args.steps)}
        print(json.dumps({"per_step_s": fn[args.mode]()}))
        return
    from cemg.fmus.builder import ensure_fmu

    ensure_fmu("GearPair"), ensure_fmu("InductionMotor")
    res = {}
    for mode in ("master", "master2", "fmpy", "libcosim"):
        out = subprocess.run(["taskset", "-c", "0", sys.executable, __file__, "--mode", mode, "--steps", str(args.steps)],
                             capture_output=True, text=True, check=True)
        res[mode] = json.loads(out.stdout.strip().splitlines()[-1])["per_step_s"]
    compute = res["master2"] - res["master"]
    print(f"steps per run: {args.steps}, two FMUs, two connections, {len(LOGGED)} logged variables, "
          f"each measurement pinned to core 0 (taskset -c 0)")
    print(f"FMU compute per step (both FMUs, from n_substeps 2 - 1): {compute * 1e6:6.2f} us")
    for mode, label in (("master", "cemg master (raw ctypes, log rows)"), ("fmpy", "fmpy FMU2Slave high-level"),
                        ("libcosim", "libcosim (libcosimpy, time-series observer)")):
        print(f"{label:45s} wall {res[mode] * 1e6:6.2f} us/step   overhead {(res[mode] - compute) * 1e6:6.2f} us/step")
    print(f"master overhead target: <= 5 us/step -> {'PASS' if res['master'] - compute <= 5e-6 else 'FAIL'}")


if __name__ == "__main__":
    main()
