"""Benchmark: a long run streams its results, so memory does not grow with the duration.

    python bench/bench_long_run.py [--durations 4 200] [--output-dir results/bench_long_run]

Runs the default scenario (both FMUs, 13 variables logged at every 10 us step, no settling) for each
duration in its own process, writing the results file the way ``cemg simulate`` does (the Parquet
observer only), and prints for each: steps, rows, wall time, peak RSS (``resource.getrusage``), the file
size, and beside them the size of the log that the master preallocated before it streamed (steps x
columns x 8 bytes; its peak was about 3.3x that). 200 s = 20 million steps: about 2 GB of rows.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHILD = r"""
import json, resource, sys, time, tomllib
from pathlib import Path
from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.observers import ParquetObserver
from cemg.cosim.scenario import parse_scenario

default, duration, out = Path(sys.argv[1]), float(sys.argv[2]), Path(sys.argv[3])
text = default.read_text()
sim = tomllib.loads(text)["simulation"]
text = text.replace(f"settle_time_s = {sim['settle_time_s']}", "settle_time_s = 0.0")
text = text.replace(f"duration_s = {sim['duration_s']}", f"duration_s = {duration}")
sc = parse_scenario(text, source=f"long run {duration:g} s", base_dir=default.parent)
writer = ParquetObserver(out)
t0 = time.perf_counter()
run_scenario(sc, progress=False, observers=[writer])
wall = time.perf_counter() - t0
print(json.dumps({"steps": sc.n_log, "rows": writer.writer.rows, "columns": len(writer.names), "wall_s": wall,
                  "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
                  "file_bytes": out.stat().st_size}))
"""


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--durations", type=float, nargs="+", default=[4.0, 200.0], help="logged durations (s)")
    p.add_argument("--output-dir", type=Path, default=ROOT / "results" / "bench_long_run")
    args = p.parse_args()
    args.output_dir.mkdir(parents=True, exist_ok=True)
    default = ROOT / "study" / "scenarios" / "default.toml"
    print(f"{'duration':>9} {'steps':>10} {'wall':>8} {'peak RSS':>9} {'file':>9} {'old log':>9}")
    for d in args.durations:
        out = args.output_dir / f"long_{d:g}s.parquet"
        r = subprocess.run([sys.executable, "-c", CHILD, str(default), str(d), str(out)], capture_output=True,
                           text=True, check=False)
        if r.returncode:
            sys.exit(f"run of {d:g} s failed: {r.stderr.strip()}")
        m = json.loads(r.stdout.strip().splitlines()[-1])
        # the former master preallocated every row of every logged-or-connected column before the first step
        old = m["steps"] * (m["columns"] + 1) * 8
        print(f"{d:>8g}s {m['steps']:>10d} {m['wall_s']:>7.1f}s {m['peak_rss_bytes'] / 2**20:>7.0f}MB "
              f"{m['file_bytes'] / 2**20:>7.0f}MB {old / 2**20:>7.0f}MB")
        out.unlink()


if __name__ == "__main__":
    main()
