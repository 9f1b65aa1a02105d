"""Benchmark: what a unit conversion on a connection costs the Python step loop, beside the same run with
identity connections, in one run, each measurement pinned to one core (``taskset -c 0``).

    python bench/bench_unit_conversion.py [--steps 50000] [--repeats 3]

The converted run gives both connections of bench_master's scenario (two project FMUs, ten logged
variables) a ``factor`` override a hair off 1 (so the plan holds an affine map: copy to the block's
scratch value, multiply, add, set from the scratch); the identity run is bench_master's scenario as is
(its connections set straight from the log row, as before units existed). Minimum over the repeats.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_master import scenario_text  # noqa: E402  (bench/ is not a package)

FACTOR = 1.0 + 2.0 ** -52


def text(steps: int, converted: bool) -> str:
    t = scenario_text(steps)
    if converted:
        t = t.replace('"mechanical.T_e" = "electrical.T_e"',
                      f'"mechanical.T_e" = {{ source = "electrical.T_e", factor = {FACTOR!r} }}')
        t = t.replace('"electrical.w_m" = "mechanical.w_m"',
                      f'"electrical.w_m" = {{ source = "mechanical.w_m", factor = {FACTOR!r} }}')
    return t


def measure(steps: int, converted: bool) -> float:
    from cemg.cosim.cosim_master import run_scenario
    from cemg.cosim.scenario import parse_scenario

    run_scenario(parse_scenario(text(1000, converted), source="warmup.toml"), progress=False, write=False)
    sc = parse_scenario(text(steps, converted), source="bench_unit_conversion.toml")
    t = time.perf_counter()
    df = run_scenario(sc, progress=False, write=False)
    assert len(df.attrs["metadata"]["warnings"]) == (2 if converted else 0)
    return (time.perf_counter() - t) / steps


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--mode", choices=["identity", "converted"], help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.mode:
        print(json.dumps({"per_step_s": measure(args.steps, args.mode == "converted")}))
        return
    from cemg.fmus.builder import ensure_fmu

    ensure_fmu("GearPair"), ensure_fmu("InductionMotor")
    best = {"identity": float("inf"), "converted": float("inf")}
    for _ in range(args.repeats):
        for mode in best:  # alternate, so that a change of machine load hits both
            out = subprocess.run(["taskset", "-c", "0", sys.executable, __file__, "--mode", mode, "--steps",
                                  str(args.steps)], capture_output=True, text=True, check=True)
            best[mode] = min(best[mode], json.loads(out.stdout.strip().splitlines()[-1])["per_step_s"])
    print(f"steps per run: {args.steps}, two FMUs, two connections, 10 logged variables, min of {args.repeats}, "
          f"pinned to core 0")
    print(f"identity connections        {best['identity'] * 1e6:7.2f} us/step")
    print(f"two converted connections   {best['converted'] * 1e6:7.2f} us/step   "
          f"(+{(best['converted'] - best['identity']) * 1e6:.2f} us/step, "
          f"{(best['converted'] - best['identity']) * 1e6 / 2:.2f} us per converted connection)")


if __name__ == "__main__":
    main()
