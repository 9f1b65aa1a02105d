"""Fixed-step co-simulation master for FMI 2.0 co-simulation FMUs (fmpy), usable as a library and a script.

    python cosim/cosim_master.py SCENARIO.toml [-o results.parquet]

Algorithm (``docs/architecture.md``): communication points ``t_n = t0 + n*h`` (an integer count times the step,
never an accumulated sum); Gauss-Seidel by default (each FMU steps in ``order`` and its outputs go to the
inputs of the FMUs after it at once), Jacobi on request (all FMUs step on the previous outputs, then all
values are exchanged). Inputs are held constant over a step (zero-order hold). The master knows nothing
of motors or gears: it connects whatever FMUs a scenario names.

Speed: the step loop calls the FMUs' ``fmi2DoStep``/``fmi2GetReal``/``fmi2SetReal`` through ctypes
function pointers taken from the library that fmpy loaded, with ``void*`` arguments; each FMU writes
its outputs straight into its row of the row buffer (``numpy`` memory), and each connection is a
``fmi2SetReal`` reading from that row. Nothing in the loop allocates but Python's float for ``t``.
The row buffer holds at most ``ROW_BUFFER_BYTES``; each time it is full its rows go to the run's
observers (:mod:`cemg.cosim.observers`: the results file, the DataFrame, a user's own), so memory does
not grow with the duration.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import signal
import sys
import tempfile
import threading
from collections import deque
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

try:
    from cemg.cosim import preflight
    from cemg.cosim.observers import MemoryObserver, ParquetObserver
    from cemg.cosim.results import ResultsWriteError
    from cemg.cosim.scenario import Scenario, ScenarioError, load_scenario, resolve_file_parameters, validate
    from cemg.fmus import builder as fmu_build
except ModuleNotFoundError as _exc:  # run as a script from a checkout that was never installed
    if _exc.name not in ("cemg", "cemg.cosim", "cemg.fmus"):
        raise
    sys.exit(f"cosim_master: the cemg package is not installed ({_exc}); install it first: python -m pip install .")

ROW_BUFFER_BYTES = 16 << 20   # the row buffer between flushes to the observers (the Parquet writer's column
                              # copies and pages add about twice that)
STEPS_PER_CHUNK = 50_000      # steps between two looks at the progress bar and at a stop request
WORKDIR_PREFIX = "cemg_run_"  # temporary folder of a run's extracted FMUs: cemg_run_<pid>_<random>
FMI_STATUS = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}


class CosimError(RuntimeError):
    """An FMU failed during a run; the message names the FMU, the time, the FMI call and its status.

    ``results_path`` is the file holding the rows logged before the failure (or None)."""

    def __init__(self, message: str, results_path: Path | None = None):
        super().__init__(message)
        self.results_path = results_path


class _StepFailure(Exception):
    def __init__(self, unit, function: str, time_s: float, status: int, step: int):
        self.unit, self.function, self.time_s, self.status, self.step = unit, function, time_s, status, step


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def resolve_fmu(sc: Scenario, alias: str) -> Path:
    """A project FMU name (built on demand by :mod:`cemg.fmus.builder`) or a .fmu path relative to the scenario."""
    ref = sc.fmus[alias].fmu
    if fmu_build.is_project_fmu(ref):
        return fmu_build.ensure_fmu(ref)
    path = Path(ref) if Path(ref).is_absolute() else sc.base_dir / ref
    if not path.is_file():
        raise sc.err(f"fmus.{alias}.fmu", f"= {ref!r}: no such file {path} and no project FMU of that name "
                                          f"(project FMUs: {', '.join(fmu_build.MODELS)})")
    return path


class FMUUnit:
    """One FMU instance with raw ctypes entry points and a logger that keeps its recent messages."""

    def __init__(self, alias: str, path: Path, model_description, workdir: Path):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free

        self.alias, self.path, self.md = alias, path, model_description
        self.vars = {v.name: v for v in model_description.modelVariables}
        self.messages = deque(maxlen=20)
        # every failure of loading is one line naming the FMU, the step and the FMU's own messages
        unzipdir = self.call("extracting the archive", extract, str(path), str(workdir / alias))
        self.slave = self.call("loading its binary", FMU2Slave, guid=model_description.guid, unzipDirectory=unzipdir,
                               modelIdentifier=model_description.coSimulation.modelIdentifier, instanceName=alias)

        def logger(env, instance, status, category, message):
            text = (message or b"").decode("utf-8", "replace").replace("%%", "%").replace("##", "#")  # FMI 2.0.4 2.1.5 escapes
            text = " ".join(text.split())  # errors quote the messages on one line
            self.messages.append(f"[{FMI_STATUS.get(status, status)}] {text}")

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.call("fmi2Instantiate", self.slave.instantiate, callbacks=self._callbacks, loggingOn=False)
        self.component = self.slave.component
        dll = self.slave.dll
        vp, sz = ctypes.c_void_p, ctypes.c_size_t
        # fresh function pointers (dll[name] does not touch fmpy's own), void* arguments: no conversions
        self.doStep = dll["fmi2DoStep"]
        self.doStep.argtypes, self.doStep.restype = [vp, ctypes.c_double, ctypes.c_double, ctypes.c_int], ctypes.c_int
        self.getReal = dll["fmi2GetReal"]
        self.getReal.argtypes, self.getReal.restype = [vp, vp, sz, vp], ctypes.c_int
        self.setReal = dll["fmi2SetReal"]
        self.setReal.argtypes, self.setReal.restype = [vp, vp, sz, vp], ctypes.c_int

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def last_messages(self) -> str:
        return "; ".join(self.messages) if self.messages else "(the FMU logged no message)"

    def call(self, what: str, fn, *args, **kwargs):
        """A set-up call through fmpy's high-level API, with the FMU's own messages in the error."""
        try:
            return fn(*args, **kwargs)
        except Exception as exc:
            detail = " ".join(str(exc).split()) or type(exc).__name__
            raise CosimError(f"FMU '{self.alias}' ({self.path}): {what} failed ({detail}): "
                             f"{self.last_messages()}") from None

    def set_start(self, name: str, value) -> None:
        v = self.vars[name]
        setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                  "Boolean": self.slave.setBoolean, "String": self.slave.setString}[v.type]
        # (fmpy's setString encodes str values itself)
        self.call(f"setting {name} = {value!r}", setter, [v.valueReference], [value])

    def free(self) -> None:
        try:
            self.slave.freeInstance()
        except Exception:
            pass


@dataclass
class _Plan:
    """Per FMU in stepping order: where its outputs go in a log row and which inputs they feed."""
    columns: list            # qualified names of the raw log row, in order
    gets: list               # (unit, vr array, n, byte offset in row)
    sets: dict               # source alias -> [(target unit, vr array, n, byte offset in row)]


def _make_plan(sc: Scenario, units: dict) -> _Plan:
    columns, gets, sets = [], [], {a: [] for a in sc.order}
    offsets = {}
    for alias in sc.order:
        u = units[alias]
        names = []
        for target_alias in sc.order:  # connection sources grouped by target: contiguous for one fmi2SetReal
            block = [(t, s) for t, s in sc.connections
                     if s.split(".")[0] == alias and t.split(".")[0] == target_alias]
            if block:
                offsets[(alias, target_alias)] = len(columns) + len(names), [t.split(".", 1)[1] for t, _ in block]
                names += [s.split(".", 1)[1] for _, s in block]
        names += [q.split(".", 1)[1] for q in sc.log if q.split(".")[0] == alias and q.split(".", 1)[1] not in names]
        if names:
            vr = np.array([u.vr(n) for n in names], dtype=np.uint32)
            gets.append((u, vr, len(names), 8 * len(columns)))
        else:
            gets.append((u, None, 0, 0))
        columns += [f"{alias}.{n}" for n in names]
    for (src, tgt), (col, inputs) in offsets.items():
        vr = np.array([units[tgt].vr(n) for n in inputs], dtype=np.uint32)
        sets[src].append((units[tgt], vr, len(inputs), 8 * col))
    return _Plan(columns, gets, sets)


def _run_steps(plan: _Plan, algorithm: str, t0: float, h: float, n_from: int, n_to: int, addr: int, stride: int):
    """Steps n in [n_from, n_to): from t0 + n*h to t0 + (n+1)*h; outputs land in the row at
    ``addr + (n - n_from)*stride`` (stride 0: a scratch row)."""
    steps = [(u.doStep, u.component, u.getReal, vr.ctypes.data if vr is not None else 0, nv, off,
              [(tu.setReal, tu.component, tvr.ctypes.data, tn, toff, tu) for tu, tvr, tn, toff in plan.sets[u.alias]], u)
             for (u, vr, nv, off) in plan.gets]
    row = addr
    if algorithm == "gauss-seidel":
        for n in range(n_from, n_to):
            t = t0 + n * h
            for do_step, comp, get, vr, nv, off, sets, u in steps:
                s = do_step(comp, t, h, 1)
                if s > 1:
                    raise _StepFailure(u, "fmi2DoStep", t, s, n)
                if nv:
                    s = get(comp, vr, nv, row + off)
                    if s > 1:
                        raise _StepFailure(u, "fmi2GetReal", t + h, s, n)
                for set_real, tcomp, tvr, tn, toff, tu in sets:
                    s = set_real(tcomp, tvr, tn, row + toff)
                    if s > 1:
                        raise _StepFailure(tu, "fmi2SetReal", t + h, s, n)
            row += stride
    else:  # Jacobi: every FMU steps on the values of the previous communication point
        for n in range(n_from, n_to):
            t = t0 + n * h
            for do_step, comp, get, vr, nv, off, sets, u in steps:
                s = do_step(comp, t, h, 1)
                if s > 1:
                    raise _StepFailure(u, "fmi2DoStep", t, s, n)
            for do_step, comp, get, vr, nv, off, sets, u in steps:
                if nv:
                    s = get(comp, vr, nv, row + off)
                    if s > 1:
                        raise _StepFailure(u, "fmi2GetReal", t + h, s, n)
            for do_step, comp, get, vr, nv, off, sets, u in steps:
                for set_real, tcomp, tvr, tn, toff, tu in sets:
                    s = set_real(tcomp, tvr, tn, row + toff)
                    if s > 1:
                        raise _StepFailure(tu, "fmi2SetReal", t + h, s, n)
            row += stride


def _exchange(plan: _Plan, addr: int, t: float) -> None:
    """Initial exchange after initialisation: every output into the row, then every connection."""
    for u, vr, nv, off in plan.gets:
        s = u.getReal(u.component, vr.ctypes.data, nv, addr + off) if nv else 0
        if s > 1:
            raise _StepFailure(u, "fmi2GetReal", t, s, -1)
    for u, vr, nv, off in plan.gets:
        for tu, tvr, tn, toff in plan.sets[u.alias]:
            s = tu.setReal(tu.component, tvr.ctypes.data, tn, addr + toff)
            if s > 1:
                raise _StepFailure(tu, "fmi2SetReal", t, s, -1)


def _describe(descriptions: dict, qualified: str) -> dict:
    alias, name = qualified.split(".", 1)
    v = next(v for v in descriptions[alias].modelVariables if v.name == name)
    return {"unit": v.unit or "", "description": v.description or ""}


def _parameter_values(md, given: dict) -> dict:
    """Every parameter of an FMU with the value the run used: the scenario's, else the declared start."""
    cast = {"Real": float, "Integer": int, "Boolean": lambda s: str(s).lower() in ("true", "1"), "String": str}
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.start is not None:
            try:
                out[v.name] = cast.get(v.type, str)(v.start)
            except ValueError:
                out[v.name] = v.start
    out.update(given)
    return out


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("cemg", "fmpy", "numpy", "pandas", "pyarrow"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


class RunInterrupted(CosimError):
    """The run was stopped by a signal (SIGTERM, SIGHUP); the rows logged so far are in ``results_path``
    (status ``interrupted``). ``signum``: the signal."""

    def __init__(self, message: str, results_path: Path | None, signum: int):
        super().__init__(message, results_path)
        self.signum = signum


class _StopOnSignal:
    """While a run steps, SIGTERM, SIGHUP and SIGINT only ask it to stop: the master finishes the block of
    steps in progress, writes what it logged with its footer (status ``interrupted``) and removes its
    temporary files, instead of dying with nothing written. Only in the main thread (where Python runs
    signal handlers); the previous handlers come back afterwards."""

    NAMES = ("SIGTERM", "SIGHUP", "SIGINT")

    def __init__(self):
        self.signum = None
        self._old = {}

    def _handler(self, signum, frame):
        self.signum = self.signum or signum

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for name in self.NAMES:
                sig = getattr(signal, name, None)
                if sig is not None:
                    self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


def _sweep_stale_workdirs() -> None:
    """Remove the FMU folders of runs whose process no longer exists (killed by SIGKILL or a power cut)."""
    for d in Path(tempfile.gettempdir()).glob(f"{WORKDIR_PREFIX}*_*"):
        try:
            pid = int(d.name[len(WORKDIR_PREFIX):].split("_", 1)[0])
            os.kill(pid, 0)
        except ValueError:
            continue
        except ProcessLookupError:
            shutil.rmtree(d, ignore_errors=True)
        except OSError:
            continue


def _load_descriptions(sc: Scenario, paths: dict) -> dict:
    from fmpy import read_model_description

    descriptions = {}
    for alias, path in paths.items():
        try:
            md = read_model_description(str(path))
        except Exception as exc:
            raise sc.err(f"fmus.{alias}.fmu", f"{path} is not a readable FMU ({exc})") from None
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise sc.err(f"fmus.{alias}.fmu", f"{path} is not an FMI 2.0 co-simulation FMU "
                                              f"(fmiVersion {md.fmiVersion}, coSimulation {md.coSimulation is not None})")
        descriptions[alias] = md
    return descriptions


def _preflight(sc: Scenario, observers: list, n_block: int, row_bytes: int) -> None:
    """Memory for the row buffer and what the observers keep, disk for the files they write."""
    memory = n_block * row_bytes + sum(ob.bytes_needed(sc.n_log)[0] for ob in observers)
    preflight.check_memory(sc, memory, f"the row buffer and the results kept in memory ({sc.n_log} rows)")
    for ob in observers:
        if isinstance(ob, ParquetObserver):
            preflight.check_disk(sc, ob.path, ob.bytes_needed(sc.n_log)[1])


def output_path(sc: Scenario, output: str | Path | None = None) -> Path:
    """``output``, else the scenario's ``simulation.output``, else ``results/<scenario name>.parquet``."""
    if output is not None:
        return Path(output)
    if sc.output is not None:
        return sc.output
    stem = Path(sc.source).stem if sc.source != "<string>" else "run"
    return Path("results") / f"{stem}.parquet"


def run_scenario(scenario: Scenario | str | Path, output: str | Path | None = None, progress: bool = True,
                 write: bool = True, observers: list | None = None):
    """Run a scenario and hand the logged rows to ``observers`` (:mod:`cemg.cosim.observers`).

    Default observers: the results file ``output`` (default: the scenario's ``simulation.output``, else
    ``results/<scenario name>.parquet``) unless ``write`` is False, and a :class:`MemoryObserver`; the call
    then returns the logged window as a DataFrame (``time`` in s, one column per logged variable;
    ``df.attrs['metadata']``, ``df.attrs['results_path']``). With ``observers`` given, only those run,
    and the call returns the DataFrame of the first :class:`MemoryObserver` among them, else None (a
    :class:`ParquetObserver` keeps its file's path in ``written``).

    Before the first step: the scenario against the FMUs, the time grid, the output folders, the disk
    space and the memory (:mod:`cemg.cosim.preflight`). The rows go to the observers in blocks of at most
    ``ROW_BUFFER_BYTES``, so memory does not grow with the duration (unless a MemoryObserver keeps them).
    An FMU failure mid-run writes the rows logged so far (metadata ``status = 'failed'``) and raises
    ``CosimError`` naming the FMU, the time, the FMI call, its status and the FMU's last messages; SIGTERM
    or SIGHUP write them with ``status = 'interrupted'`` and raise :class:`RunInterrupted`, SIGINT the
    same and raises ``KeyboardInterrupt``; bad scenarios raise ``ScenarioError``. The FMUs' temporary
    folder is removed on every way out.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    out_path = output_path(sc, output)

    paths = {a: resolve_fmu(sc, a) for a in sc.fmus}
    descriptions = _load_descriptions(sc, paths)
    validate(sc, descriptions)
    resolve_file_parameters(sc, descriptions)
    preflight.check_time_grid(sc)
    if observers is None:
        observers = ([ParquetObserver(out_path)] if write else []) + [MemoryObserver()]
    for ob in observers:
        if isinstance(ob, ParquetObserver):
            preflight.check_output_path(sc, ob.path)

    h, t0 = sc.step_s, sc.start_time_s
    n_settle, n_log = sc.n_settle, sc.n_log
    meta = {
        "format": "cemg-results-1", "scenario_file": sc.source, "scenario": sc.text, "seed": sc.seed,
        "step_s": h, "start_time_s": t0, "settle_time_s": sc.settle_time_s, "duration_s": sc.duration_s,
        "log_start_time_s": t0 + n_settle * h, "algorithm": sc.algorithm, "order": sc.order,
        "connections": [f"{s} -> {t}" for t, s in sc.connections],
        "fmus": {a: {"fmu": sc.fmus[a].fmu, "file": paths[a].name, "sha256": _sha256(paths[a]),
                     "model_name": descriptions[a].modelName, "guid": descriptions[a].guid,
                     "parameters": sc.fmus[a].parameters, "inputs": sc.fmus[a].inputs,
                     "parameter_values": _parameter_values(descriptions[a], sc.fmus[a].parameters)} for a in sc.fmus},
        "labels": sc.labels,
        "versions": _versions(),
    }
    _sweep_stale_workdirs()
    units: dict = {}
    failure = None
    started = []        # observers whose start() succeeded: they are finished or aborted
    results = []
    workdir = None
    with _StopOnSignal() as stop:
        try:
            workdir = Path(tempfile.mkdtemp(prefix=f"{WORKDIR_PREFIX}{os.getpid()}_"))
            for alias in sc.order:
                units[alias] = FMUUnit(alias, paths[alias], descriptions[alias], workdir)
            for u in units.values():
                spec = sc.fmus[u.alias]
                u.call("fmi2SetupExperiment", u.slave.setupExperiment, None, t0)
                u.call("fmi2EnterInitializationMode", u.slave.enterInitializationMode)
                for name, value in {**spec.parameters, **spec.inputs}.items():
                    u.set_start(name, value)
                u.call("fmi2ExitInitializationMode", u.slave.exitInitializationMode)
            plan = _make_plan(sc, units)
            ncol = len(plan.columns)
            meta["columns"] = {q: _describe(descriptions, q) for q in plan.columns}  # each observer keeps its own
            row_bytes = 8 * ncol
            n_block = max(1, min(n_log, ROW_BUFFER_BYTES // row_bytes))
            try:
                for ob in observers:
                    ob.bind(plan.columns, sc.log, meta)
            except ValueError as exc:
                raise CosimError(f"{sc.source}: {exc}") from None
            _preflight(sc, observers, n_block, row_bytes)
            for ob in observers:
                ob.start(n_block, n_log)
                started.append(ob)
            buf = np.zeros((n_block, ncol))
            scratch = np.zeros((1, ncol))
            base, sbase = buf.ctypes.data, scratch.ctypes.data
            from tqdm.auto import tqdm

            bar = tqdm(total=n_settle + n_log - 1, unit="step", unit_scale=True, disable=not progress,
                       desc=Path(sc.source).stem, mininterval=0.5)
            chunk = min(max(1000, (n_settle + n_log) // 200), STEPS_PER_CHUNK)
            row = first = 0  # next row to log; first row held in buf
            # global row r is written by step r + n_settle - 1 (row 0 of a run without settling: by the
            # initial exchange)

            def flush(upto: int) -> None:
                nonlocal first
                if upto > first:
                    time_s = t0 + (n_settle + np.arange(first, upto)) * h
                    for ob in observers:
                        ob.observe(first, time_s, buf[:upto - first])
                first = upto

            try:
                _exchange(plan, sbase if n_settle > 0 else base, t0)
                if n_settle == 0:
                    row = 1
                # settling: steps 0 .. n_settle-2 write the scratch row; step n_settle-1 writes row 0
                for a in range(0, max(n_settle - 1, 0), chunk):
                    if stop.signum:
                        break
                    b = min(a + chunk, n_settle - 1)
                    _run_steps(plan, sc.algorithm, t0, h, a, b, sbase, 0)
                    bar.update(b - a)
                while row < n_log and not stop.signum:
                    k = min(chunk, first + n_block - row, n_log - row)
                    n_from = row + n_settle - 1
                    _run_steps(plan, sc.algorithm, t0, h, n_from, n_from + k, base + (row - first) * row_bytes,
                               row_bytes)
                    row += k
                    bar.update(k)
                    if row == first + n_block:
                        flush(row)
            except _StepFailure as f:
                row = max(first, f.step + 1 - n_settle)
                failure = (f"FMU '{f.unit.alias}' ({f.unit.path.name}) returned {FMI_STATUS.get(f.status, f.status)} "
                           f"from {f.function} at t = {f.time_s:.9g} s (step {f.step}): {f.unit.last_messages()}")
            finally:
                bar.close()
            if stop.signum and failure is None and row < n_log:
                failure = f"stopped by {signal.Signals(stop.signum).name}"
            flush(row)
            for u in units.values():
                try:
                    u.slave.terminate()
                except Exception:
                    pass
            meta["status"] = "complete" if failure is None else (
                "interrupted" if failure.startswith("stopped by") else "failed")
            meta["error"] = failure
            meta["rows"] = int(row)
            meta["stopped_at_s"] = float(t0 + (n_settle + row - 1) * h) if row else None
            meta["created"] = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")
            results = [ob.finish(meta) for ob in observers]
            started = []
        except ResultsWriteError as exc:
            raise CosimError(f"{sc.source}: {exc}") from None
        finally:
            for ob in started:
                ob.abort()
            for u in units.values():
                u.free()
            if workdir is not None:
                shutil.rmtree(workdir, ignore_errors=True)

    written = next((r for r, ob in zip(results, observers) if isinstance(ob, ParquetObserver)), None)
    if stop.signum:
        where = f"; {meta['rows']} rows kept in {written}" if written else ""
        name = signal.Signals(stop.signum).name
        if stop.signum == signal.SIGINT:
            raise KeyboardInterrupt(f"{sc.source}: interrupted by {name} (status {meta['status']}){where}")
        raise RunInterrupted(f"{sc.source}: stopped by {name} (status {meta['status']}){where}", written, stop.signum)
    if failure is not None:
        raise CosimError(f"{sc.source}: {failure}. The {meta['rows']} rows logged before it are in {written}", written)
    df = next((r for r, ob in zip(results, observers) if isinstance(ob, MemoryObserver)), None)
    if df is not None:
        df.attrs["results_path"] = str(written) if written else None
    return df


def main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="cosim_master", description="Run a CEMG co-simulation scenario (TOML).")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("-o", "--output", help="results file (Parquet); default: the scenario's simulation.output")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    try:
        sc = load_scenario(args.scenario)
        writer = ParquetObserver(output_path(sc, args.output))  # the file only: memory stays bounded
        run_scenario(sc, progress=not args.no_progress, observers=[writer])
    except RunInterrupted as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 128 + signal.SIGINT
    except (ScenarioError, CosimError, fmu_build.FMUBuildError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {writer.written} ({writer.writer.rows} rows, {len(writer.names)} variables)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
