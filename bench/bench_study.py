"""Benchmark: the full reference study with the default seeds (8 cases x 2 SNR x 2 channels x 3 seeds =
96 VMDs of 400,000 samples, 480 LE + CD), from nothing cached, on all cores (2 worker processes).

    python bench/bench_study.py [--output-dir DIR] [--workers 2]

Target: at most 10 minutes on the 2-core machine. Prints the time of each stage.
"""
import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cemg.study.study import StudyConfig, run_study  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--output-dir", default=None, help="default: a fresh temporary folder (nothing cached)")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    out = Path(a.output_dir) if a.output_dir else Path(tempfile.mkdtemp(prefix="cemg_study_"))
    t = time.perf_counter()
    res = run_study(StudyConfig(output_dir=out, workers=a.workers, progress=True))
    total = time.perf_counter() - t
    tm = res["timings"]
    print(f"output: {out}")
    print(f"simulations: {tm['n_simulated']} runs in {tm['simulations_s']:.1f} s")
    print(f"analyses:    {tm['n_analysed']} tasks (VMD K=5 of 400,000 samples + TSA + 5 x LE/CD) in {tm['analyses_s']:.1f} s")
    print(f"report:      {tm['report_s']:.1f} s")
    print(f"total:       {total:.1f} s  (target <= 600 s) -> {'PASS' if total <= 600 else 'FAIL'}")
    if not a.output_dir:
        print(f"(kept {out}; remove it with: rm -r {out})")


if __name__ == "__main__":
    main()
