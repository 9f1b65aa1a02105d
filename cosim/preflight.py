"""Pre-flight checks of a run, before its first step: what would otherwise fail (or go silently wrong)
after the whole simulation. Each raises :class:`cemg.cosim.scenario.ScenarioError` with one line naming
the scenario file, the key or path, and what is allowed.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from cemg.cosim.scenario import Scenario


def check_time_grid(sc: Scenario) -> None:
    """Every communication point ``t0 + n h`` of the run, n = 0 .. n_settle + n_log, must be distinct
    from the next one. Each is one product and one sum, each rounded to nearest, so its error is at most
    one ulp of the largest |t| (IEEE 754 rounding; Goldberg 1991, "What every computer scientist should
    know about floating-point arithmetic", section 1.2): ``h > 2 ulp(t_max)`` keeps consecutive points
    apart. (At ``t0 = 1e12`` s, ulp = 1.2e-4 s: a 10 us step is not representable.)"""
    n = sc.n_settle + sc.n_log
    t_max = max(abs(sc.start_time_s), abs(sc.start_time_s + n * sc.step_s))
    ulp = math.ulp(t_max)
    if not sc.step_s > 2 * ulp:
        raise sc.err("simulation.step_s", f"= {sc.step_s!r} s is below the resolution of the time grid: at "
                                          f"t = {t_max:.6g} s doubles are {ulp:.3g} s apart, so t0 + n*h would "
                                          f"not give distinct times; allowed: step_s > {2 * ulp:.3g} s (or a "
                                          f"start_time_s closer to 0)")


def check_output_path(sc: Scenario, path: Path) -> None:
    """The results file's folder exists or can be made, is a folder, and can be written; the path itself is
    not a folder."""
    path = Path(path)
    if path.is_dir():
        raise sc.err("simulation.output", f"results file {path} is a folder; give a file name (.parquet)")
    folder = path.parent
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise sc.err("simulation.output", f"results file {path}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise sc.err("simulation.output", f"results file {path}: folder {existing} is not writable")


def check_disk(sc: Scenario, path: Path, needed_bytes: int) -> None:
    """Free space on the results file's file system and the process's file size limit (``ulimit -f``)
    against the expected size of the file."""
    if needed_bytes <= 0:
        return
    existing = Path(path).parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    st = os.statvfs(existing)
    free = st.f_bavail * st.f_frsize
    if needed_bytes > free:
        raise sc.err("simulation.duration_s", f"the results file {path} needs about {_size(needed_bytes)}, "
                                              f"{existing} has {_size(free)} free; free space, log fewer "
                                              f"variables or a shorter duration_s")
    try:
        import resource
    except ImportError:
        return
    soft = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if soft != resource.RLIM_INFINITY and needed_bytes > soft:
        raise sc.err("simulation.duration_s", f"the results file {path} needs about {_size(needed_bytes)}, more "
                                              f"than this process's file size limit {_size(soft)} (ulimit -f)")


def available_memory() -> int | None:
    """Bytes of memory available to new allocations (Linux ``MemAvailable``), None where unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(sc: Scenario, needed_bytes: int, what: str) -> None:
    """``needed_bytes`` (the row buffer and what the observers keep in memory) against the available memory."""
    free = available_memory()
    if free is not None and needed_bytes > free:
        raise sc.err("simulation.duration_s", f"{what} need {_size(needed_bytes)} of memory, {_size(free)} is "
                                              f"available; write the results to a file only (cemg simulate, or "
                                              f"run_scenario(..., observers=[ParquetObserver(path)])), log fewer "
                                              f"variables or a shorter duration_s")


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} PiB"
