"""Cost per point of the detectability map v2 (study/sweeps/detectability_map_v2.toml), and its throughput on 1 and 2
workers: a slice of the map's own spec (two base points, the healthy and a 60 % crack at "25 lb", each with its
8 s run and its methods tasks on the map's SNR axes) run from nothing cached on an embedded Dask cluster of 1 and
then of 2 workers, beside the full map's plan (its points, tasks and record-seconds per kind of task), which the
measured cost per task and per simulated second turn into the full map's expected wall time on N workers.

    python bench/bench_map_cost.py [--workers 1 2]
"""
import argparse
import collections
import copy
import tempfile
import time
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from cemg.study.cache import ArtefactCache
from cemg.study.sweep import iter_points, run_sweep, task_planner
from cemg.study.sweep_spec import load_spec, parse_spec, shipped_sweep

MAP = "detectability_map_v2"


def plan_totals(spec) -> tuple:
    """(points, simulated s, {(channel, measurement): (tasks, record s)}) of a spec's plan."""
    of = task_planner(spec)
    sim_s, kinds, n = 0.0, collections.defaultdict(lambda: [0, 0.0]), 0
    with tempfile.TemporaryDirectory() as tmp:
        for p in iter_points(spec, ArtefactCache(tmp)):
            n += 1
            duration = p.settings.get("duration_s", spec.simulation.get("duration_s"))
            sim_s += duration + spec.simulation.get("settle_time_s", 0.0)
            for t in of(p):
                k = kinds[(t.channel, t.measurement)]
                k[0] += 1
                k[1] += sum(t.inputs["record_lengths_s"] or [duration])
    return n, sim_s, dict(kinds)


def slice_doc() -> dict:
    doc = tomllib.loads(shipped_sweep(MAP).read_text())
    part = copy.deepcopy(doc)
    part["grid"] = [{"load": ["25lb"], "crack_percent": [0, 60]}]
    part["report"] = {"transfer": False}
    return part


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    a = ap.parse_args()
    full = load_spec(shipped_sweep(MAP))
    n_full, sim_full, kinds_full = plan_totals(full)
    doc = slice_doc()
    part = parse_spec(doc, f"{MAP} (slice)")
    n_part, sim_part, kinds_part = plan_totals(part)
    print(f"full map: {n_full} points, {sim_full:g} simulated s, tasks by (channel, measurement): "
          + ", ".join(f"{k[0]}/{k[1]}: {v[0]} tasks, {v[1]:g} record s" for k, v in kinds_full.items()))
    print(f"slice: {n_part} points, {sim_part:g} simulated s, "
          + ", ".join(f"{k[0]}/{k[1]}: {v[0]} tasks" for k, v in kinds_part.items()))
    record_s_part = sum(v[1] for v in kinds_part.values())
    record_s_full = sum(v[1] for v in kinds_full.values())
    for w in a.workers:
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_sweep(parse_spec(doc, f"{MAP} (slice)"), output_dir=Path(out), workers=w, progress=False)
            wall = time.perf_counter() - t0
        # the full map's expected wall time: the slice's wall time scaled by the record-seconds analysed (the
        # bulk of the work) - a first estimate, which the full map's own run replaces
        print(f"{w} worker(s): slice {wall:.1f} s wall = {wall / n_part:.1f} s per point, "
              f"{sum(v[0] for v in kinds_part.values()) / wall:.2f} tasks/s; full map expected "
              f"{wall * record_s_full / record_s_part / 60:.1f} min on {w} worker(s) of this machine, "
              f"{wall * record_s_full / record_s_part / 60 * w / 32:.1f} min on 32 such workers")


if __name__ == "__main__":
    main()
