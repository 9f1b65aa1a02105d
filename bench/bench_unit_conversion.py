"""Benchmark: what a unit conversion on a connection costs the Python step loop, beside the same run with
identity connections, in one run, each measurement pinned to one core (``taskset -c 0``).

    python bench/bench_unit_conversion.py [--steps 50000] [--repeats 3]

The converted run gives both connections of bench_master's scenario (two project FMUs, ten logged
variables) a ``factor`` override a hair off 1 (so the plan holds an affine map: copy to the block's
scratch value, multiply, add, set from the scratch); the identity run is bench_master's scenario as is
(its connections set straight from the log row, as before units existed). The two runs alternate in
one pinned process, so that a change of machine load hits both; each is timed by the process's CPU time
(``time.process_time``: time the core spent on other work does not count); minimum of each.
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


def measure(steps: int, repeats: int) -> dict:
    """Both runs alternately in this process, ``repeats`` times each; the minimum per step of each."""
    from cemg.cosim.cosim_master import run_scenario
    from cemg.cosim.scenario import parse_scenario

    best = {"identity": float("inf"), "converted": float("inf")}
    for converted in (False, True):  # warm-up: imports, FMU extraction, first calls
        run_scenario(parse_scenario(text(1000, converted), source="warmup.toml"), progress=False, write=False)
    for _ in range(repeats):
        for mode in best:
            sc = parse_scenario(text(steps, mode == "converted"), source="bench_unit_conversion.toml")
            t = time.process_time()  # CPU time of this process: other work on the shared core does not count
            df = run_scenario(sc, progress=False, write=False)
            best[mode] = min(best[mode], (time.process_time() - t) / steps)
            assert len(df.attrs["metadata"]["warnings"]) == (2 if mode == "converted" else 0)
    return best


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.inner:
        print(json.dumps(measure(args.steps, args.repeats)))
        return
    from cemg.fmus.builder import ensure_fmu

    ensure_fmu("GearPair"), ensure_fmu("InductionMotor")
    out = subprocess.run(["taskset", "-c", "0", sys.executable, __file__, "--inner", "--steps", str(args.steps),
                          "--repeats", str(args.repeats)], capture_output=True, text=True, check=True)
    best = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"steps per run: {args.steps}, two FMUs, two connections, 10 logged variables, the two runs alternated "
          f"{args.repeats} times in one process pinned to core 0, minimum of each")
    print(f"identity connections        {best['identity'] * 1e6:7.2f} us/step (CPU)")
    print(f"two converted connections   {best['converted'] * 1e6:7.2f} us/step (CPU)   "
          f"(+{(best['converted'] - best['identity']) * 1e6:.2f} us/step, "
          f"{(best['converted'] - best['identity']) * 1e6 / 2:.2f} us per converted connection)")


if __name__ == "__main__":
    main()
