"""Benchmark: the CPU an idle embedded Dask cluster takes, with Dask's defaults beside the settings of
``cemg.study.sweep.EMBEDDED_DASK_CONFIG`` (malloc settings; profiler, tick and monitors slowed down), in one
run. On a machine whose every core runs a worker, that CPU time is taken from the sweep's tasks.

    python bench/bench_dask_idle.py [--workers 2] [--seconds 15]

Prints the CPU time of the client process (scheduler and nannies in it) and of the worker processes over
``--seconds`` of idling, in % of one core.
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def idle_cpu(config: dict, workers: int, seconds: float) -> tuple[float, float]:
    """(% of one core in the client process, in all workers) of an idle LocalCluster made under ``config``."""
    import dask
    import psutil
    from distributed import Client, LocalCluster

    with dask.config.set(config):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               silence_logs=40, dashboard_address="127.0.0.1:0")
    client = Client(cluster)
    try:
        time.sleep(3)   # past the start-up
        me = psutil.Process()
        kids = me.children(recursive=True)

        def cpu(p):
            t = p.cpu_times()
            return t.user + t.system

        t0 = {p.pid: cpu(p) for p in [me, *kids]}
        time.sleep(seconds)
        main = (cpu(me) - t0[me.pid]) / seconds * 100
        rest = sum(cpu(p) - t0[p.pid] for p in kids) / seconds * 100
    finally:
        client.close()
        cluster.close()
    return main, rest


def main():
    from cemg.study.sweep import EMBEDDED_DASK_CONFIG

    p = argparse.ArgumentParser()
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seconds", type=float, default=15.0)
    a = p.parse_args()
    print(f"idle LocalCluster of {a.workers} worker processes, {a.seconds:g} s, CPU in % of one core:")
    for label, config in (("Dask's defaults", {}), ("EMBEDDED_DASK_CONFIG", EMBEDDED_DASK_CONFIG)):
        main_pct, workers_pct = idle_cpu(config, a.workers, a.seconds)
        print(f"  {label:<22s} client {main_pct:5.1f} %  workers {workers_pct:5.1f} %  total {main_pct + workers_pct:5.1f} %",
              flush=True)


if __name__ == "__main__":
    main()
