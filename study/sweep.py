"""The sweep engine: a sweep spec (:mod:`cemg.study.sweep_spec`) -> one simulation per grid point and one
analysis per (point, channel, SNR, seed), run as Dask tasks, each artefact in the content-addressed cache
(:mod:`cemg.study.cache`) -> ``features.parquet``, the labelled data set (:mod:`cemg.study.dataset`) and the
report.

    cemg sweep SPEC.toml [--scheduler tcp://host:port [--scheduler-timeout S]] [--workers N] [-o DIR]
               [--cache DIR] [--max-points N] [--retry-failed]

Before the first simulation (:func:`preflight`, docs/sweeps.md "Pre-flight"): the grid's size, counted from
its axes, against ``--max-points``; the spec's settings; the output and cache folders; the scheduler (a Dask
scheduler must answer within ``--scheduler-timeout``); while planning, each point against the run it will
produce (record lengths within the logged duration, the VMD settings by the VMD's own checks).

Execution (``dask.distributed``): without a scheduler address an embedded ``LocalCluster`` of ``workers``
processes with one thread each; with one, the existing cluster (``dask scheduler`` + ``dask worker``
processes, which must see the cache folder and have cemg installed). Planning is lazy (:func:`iter_plan`):
a point is planned when its simulation is submitted, at most two per worker ahead. A task whose worker
dies is rescheduled by Dask on another worker (plus ``RETRIES`` retries of a task that raises); a task
that still fails is reported after the others finished, so finished work stays in the cache. A point whose
simulation fails (its FMU crashes or hangs: each simulation is supervised, :func:`simulate_task`) is a bad
point, not a task error: recorded in ``<cache>/failed/``, named in the result and the report, its tasks
not run, and not run again by a later sweep unless ``--retry-failed``.

Cache keys (everything that determines an artefact, docs/sweeps.md):

* a run: the scenario text of the point (template + case + grid values + [simulation] overrides) with each
  ``stiffness_table`` replaced by the SHA-256 of the table's content; the FMUs' identities
  (:func:`fmu_identity`: the archive without its stiffness tables, so adding a table to the FMU's
  resources changes no run that does not use it); the master's code; the cemg version;
* an analysis: its run's key, the channel, SNR, seed and noise seed, the analysis settings and the
  analysis code;
* a methods row set (``[analysis] methods = true``): the same, with the methods' settings (no VMD setting)
  and the record lengths; a measurement preset's (``[noise] presets``): the variable it reads and the
  preset's full parameters (:meth:`cemg.analysis.sensors.PresetChain.parameters`) in place of the SNR;
* a window set: its run's key, the channels, SNR, seed, noise seeds, the data-set settings and the code.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import shutil
import sys
import zipfile
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np
import pandas as pd

from cemg.study.cache import ArtefactCache, content_key, file_sha256, write_atomic
from cemg.study.dataset import dataset_summary
from cemg.study.sweep_spec import (ACCELERATION_VARIABLE, ANALYSES_PER_POINT, AWGN, MAX_POINTS, SweepSpec,
                                   SweepSpecError, check_map_grid, check_size, check_spec, load_spec)
from cemg.errors import CemgError

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

RETRIES = 2
#: how long ``--scheduler ADDRESS`` may take to answer as a Dask scheduler, s (--scheduler-timeout)
SCHEDULER_TIMEOUT_S = 10.0
THREAD_ENV = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: glibc malloc settings of the embedded cluster's worker processes (dask.distributed's nanny sets them
#: before it spawns a worker; None unsets). Dask sets MALLOC_TRIM_THRESHOLD_ = 65536 so that workers hand
#: memory back to the system; setting it turns off glibc's dynamic mmap threshold (mallopt(3)), so every
#: array above 128 KiB is a fresh mmap whose pages fault in again, and the tasks here make many such
#: arrays (VMD spectra, TSA grids, distance rows). Without it, and with the one arena of the process (the
#: task thread of a Dask worker would otherwise allocate from a second, mmap-backed one), the tasks run at
#: the speed they have in a plain process pool (bench/bench_study.py; docs/sweeps.md).
WORKER_MALLOC_ENV = {"MALLOC_TRIM_THRESHOLD_": None, "MALLOC_ARENA_MAX": 1}
#: Dask settings of the embedded cluster: its malloc settings, and its periodic housekeeping slowed down
#: (the statistical profiler every 10 ms, the event-loop tick every 20 ms, the system monitor every
#: 0.5 s, the nanny's memory check every 0.1 s): an idle cluster's CPU time, on a machine whose every core
#: runs a worker, is taken from the tasks (bench/bench_dask_idle.py prints it with Dask's defaults and with
#: these). They only feed the dashboard and Dask's own diagnostics.
EMBEDDED_DASK_CONFIG = {
    **{f"distributed.nanny.pre-spawn-environ.{k}": v for k, v in WORKER_MALLOC_ENV.items()},
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


class SweepError(CemgError, RuntimeError):
    """A sweep whose tasks failed (after retries); finished artefacts are kept in the cache."""


# ------------------------------------------------------------------------------------------ identities

#: the modules of cemg.study whose code computes an analysis artefact from a run (the tasks, the record and
#: channel readers); the rest of the package (reports, figures, the study's CLI) only reads the artefacts, so
#: a change there recomputes nothing (a report fix must not throw away an hour of methods tasks)
STUDY_ANALYSIS_MODULES = ("cemg.study.sweep", "cemg.study.channels")


@lru_cache(maxsize=None)
def _package_code_hash(package: str) -> str:
    """SHA-256 of the Python sources of a cemg package (the "code version" of what it computes); for a module
    of cemg.study, of :data:`STUDY_ANALYSIS_MODULES` and that module only (a package's other modules then
    decide nothing the artefact holds)."""
    h = hashlib.sha256()
    for f in code_files(package):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def code_files(package: str) -> list[Path]:
    """The source files whose content is the code version of ``package`` (:func:`_package_code_hash`)."""
    import importlib

    module = Path(importlib.import_module(package).__file__).resolve()
    if module.name == "__init__.py":
        return sorted(module.parent.glob("*.py"))
    names = dict.fromkeys([*STUDY_ANALYSIS_MODULES, package]) if package.startswith("cemg.study.") else [package]
    return sorted(Path(importlib.import_module(n).__file__).resolve() for n in names)


def _code_version(*packages: str) -> dict:
    """The versions of cemg, Python and the numerical packages (as the results metadata records them), and
    the source hashes of the cemg packages that compute the artefact."""
    from cemg.cosim.run_metadata import versions as _versions

    return {"versions": _versions(), **{p: _package_code_hash(p) for p in packages}}


def fmu_identity(path: str | Path) -> str:
    """SHA-256 of an FMU archive's members (names and contents) except the mesh stiffness tables in its
    ``resources/`` (files that begin with the table format line): the binaries, model description and
    other resources decide what the FMU computes; the one table a run reads is hashed on its own."""
    from cemg.stiffness.table_file import FORMAT_LINE

    st = Path(path).stat()
    return _fmu_identity(str(path), st.st_size, st.st_mtime_ns, FORMAT_LINE.encode())


@lru_cache(maxsize=64)
def _fmu_identity(path: str, size: int, mtime_ns: int, table_magic: bytes) -> str:
    h = hashlib.sha256()
    with zipfile.ZipFile(path) as z:
        for info in sorted(z.infolist(), key=lambda i: i.filename):
            if info.is_dir():
                continue
            data = z.read(info)
            if info.filename.startswith("resources/") and data.startswith(table_magic):
                continue
            h.update(info.filename.encode() + b"\0" + hashlib.sha256(data).digest())
    return h.hexdigest()


# ------------------------------------------------------------------------------------------- planning

@dataclass
class Point:
    """One grid point: its values, labels, scenario text to run and the cache inputs of its run."""
    index: int
    values: dict
    labels: dict
    name: str
    text: str
    base_dir: str            # where relative paths of the scenario start (the template's folder)
    run_inputs: dict
    run_key: str = ""
    crack_percent: float | None = None
    source: str = ""         # where the point's scenario comes from, for messages: "<spec file> point <name>"
    label_units: dict = field(default_factory=dict)   # units of the FMU parameter axes (model descriptions)
    settings: dict = field(default_factory=dict)      # its grid's own settings (sweep_spec.GRID_SETTINGS)


def _slug(v) -> str:
    return f"{v:g}".replace(".", "p").replace("-", "m") if isinstance(v, float) else str(v)


#: the grid axes that the case's own name spells out (cemg.study.case.Case.name)
CASE_NAME_AXES = ("crack_percent", "crack_angle_deg", "crack_path", "load", "gear_torque_Nm", "V_ll_V", "f_s_Hz",
                  "spall_depth_um", "spall_length_mm", "spall_position_mm", "missing_tooth", "broken_tooth",
                  "pinion_runout_um", "gear_runout_um", "pitch_error_um",  # the faults: cemg.study.case.FAULT_FIELDS
                  "speed_Hz", "friction_mu", "template")   # the condition knobs (Case.name tags them)


def _point_name(values: dict, case, settings: dict | None = None) -> str:
    """A readable name, unique over the grid: the case's name (crack, load and supply), then every other
    axis' value. It is the file stem of the point's artefacts and its ``case`` label, so that two points
    that differ in any knob (an FMU parameter axis included) never share a case name (the cache key, not
    the name, decides identity)."""
    parts = [case.name] if case is not None else []
    parts += [f"{a.split('.', 1)[-1]}{_slug(v)}" for a, v in values.items() if a not in CASE_NAME_AXES]
    if settings and "duration_s" in settings:   # a grid's own run length: the same case run longer
        parts.append(f"{_slug(float(settings['duration_s']))}s")
    return "_".join(parts) or "run"


def _parameter_unit(description, name: str) -> str:
    """The unit of an FMU parameter from its model description ("" when it declares none)."""
    from cemg.cosim.units import unit_of

    for v in description.modelVariables:
        if v.name == name:
            return unit_of(v) or ""
    return ""


def _template_doc(spec: SweepSpec, values: dict):
    """The scenario document of one point and its Case (None when the grid has no case axis); a case's
    document logs the crack level its gear pair simulates (``[channels] crack_level``), which every analysis
    checks against the case's label."""
    from cemg.study.case import Case, CaseError, shipped_scenario
    from cemg.study.channels import channels_of_doc, role

    case_values = {a: v for a, v in values.items() if a in spec.case_axes}
    if case_values:
        if "gear_torque_Nm" in case_values:
            case_values["load"] = None
        try:
            case = Case(**{"template": spec.scenario, **case_values})   # a template axis wins over [sweep]
            doc = case.scenario_doc()
            crack = role(channels_of_doc(doc, spec.scenario), "crack_level", f"sweep.scenario = {spec.scenario!r}")
        except CemgError as exc:   # CaseError, or a template that declares no crack_level channel
            raise SweepSpecError(f"{spec.source}: grid point {values}: {exc}") from None
        logged = doc.setdefault("log", {}).setdefault("variables", [])
        logged += [crack] if crack not in logged else []
        return doc, case
    try:
        return tomllib.loads(shipped_scenario(spec.scenario).read_text()), None
    except CaseError as exc:
        raise SweepSpecError(f"{spec.source}: sweep.scenario: {exc}") from None


def _shared_table(spec_value: str, cache: ArtefactCache) -> tuple[str, str]:
    """(the stiffness_table value to run with, the SHA-256 of the table's content). A shipped reference
    table keeps its name (the FMU carries it); any other table is copied into the sweep cache
    (``<cache>/tables/``, content-addressed), so every worker that sees the cache sees the table."""
    from cemg.stiffness.table_file import REFERENCE_DIR, resolve_table

    path = resolve_table(spec_value)
    digest = file_sha256(path)
    if path.parent.resolve() == REFERENCE_DIR.resolve():
        return path.name, digest
    dest = (cache.root / "tables" / f"tvms_{digest[:16]}.txt").resolve()
    if not (dest.is_file() and file_sha256(dest) == digest):
        write_atomic(dest, lambda p: shutil.copyfile(path, p))
    return str(dest), digest


def plan_points(spec: SweepSpec, cache: ArtefactCache) -> list[Point]:
    """Every grid point's scenario at once (:func:`iter_points` as a list)."""
    return list(iter_points(spec, cache))


def iter_points(spec: SweepSpec, cache: ArtefactCache) -> Iterator[Point]:
    """The grid points one at a time (a generator, so that a sweep plans a point when it submits it, in
    memory that does not grow with the grid): each point's scenario, checked against its FMUs' model
    descriptions, and its run's cache key.

    Each point's scenario document is built once and written as TOML once (the text the run records); the
    run's key is the same document with every stiffness table replaced by its content's hash and without the
    ``[channels]`` table, which names what the analysis reads and changes nothing the master computes."""
    import copy

    import tomli_w
    from cemg.cosim.unit import resolve_fmu
    from cemg.cosim.scenario import ScenarioError, scenario_from_doc, validate
    from cemg.study.case import shipped_scenario
    from cemg.stiffness.table_file import TableNotFoundError
    from fmpy import read_model_description

    base_dir = shipped_scenario(spec.scenario).parent   # relative FMU paths: from the template's folder
    descriptions, identities = {}, {}
    code = _code_version("cemg.cosim")   # once: importlib.metadata parses each package's METADATA per call
    checked_rates, seen_runs = set(), set()
    i = -1
    for values, settings in spec.points_with_settings():
        doc, case = _template_doc(spec, values)
        if case is not None:
            base_dir = shipped_scenario(case.template).parent
        fmus = doc.get("fmus", {})
        for axis in (a for a in spec.parameter_axes if a in values):   # a sub-grid may leave an axis out
            alias, name = axis.split(".", 1)
            if alias not in fmus:
                raise SweepSpecError(f"{spec.source}: grid.{axis}: the scenario has no FMU {alias!r} "
                                     f"(it has {sorted(fmus)})")
            fmus[alias].setdefault("parameters", {})[name] = values[axis]
        sim = doc.setdefault("simulation", {})
        sim.update(spec.simulation)
        sim.update({k: settings[k] for k in ("duration_s",) if k in settings})   # the point's grid's own
        sim.pop("output", None)
        logged = doc.setdefault("log", {}).setdefault("variables", [])
        logged += [q for q in [spec.angle_channel, *spec.channels.values()] if q not in logged]
        name = _point_name(values, case, settings)
        labels = dict(doc.get("labels", {})) if case is not None else {}   # the case's, with its condition
        labels.update({a: v for a, v in values.items()})
        if case is not None:
            labels["case"] = name   # the case's knobs and every parameter axis
        doc["labels"] = labels
        keyed = copy.deepcopy(doc)   # a copy whose table values become content hashes
        keyed.pop("channels", None)
        tables = {}
        for alias, f in fmus.items():
            value = f.get("parameters", {}).get("stiffness_table")
            if isinstance(value, str):
                try:
                    f["parameters"]["stiffness_table"], tables[alias] = _shared_table(value, cache)
                except TableNotFoundError as exc:
                    raise SweepSpecError(f"{spec.source}: grid point {values}: fmus.{alias}.parameters."
                                         f"stiffness_table: {exc}") from None
                keyed["fmus"][alias]["parameters"]["stiffness_table"] = {"sha256": tables[alias]}
        text = tomli_w.dumps(doc)
        source = f"{spec.source} point {name}"
        try:
            sc = scenario_from_doc(doc, text=text, source=source, base_dir=base_dir)
            # by the FMU's file, not its alias: a template axis puts other FMUs under one alias (dol's
            # InductionMotor and vf_drive's InductionMotorV are both "electrical")
            paths = {alias: str(resolve_fmu(sc, alias)) for alias in sc.fmus}
            for path in paths.values():
                if path not in descriptions:
                    descriptions[path] = read_model_description(path)
                    identities[path] = fmu_identity(path)
            validate(sc, {alias: descriptions[path] for alias, path in paths.items()})
        except ScenarioError as exc:
            raise SweepSpecError(f"{spec.source}: grid point {values}: {exc}") from None
        _check_against_run(spec, sc, checked_rates, spec.record_lengths_of(settings))
        run_inputs = {"artefact": "run", "scenario": tomli_w.dumps(keyed),
                      "fmus": {a: identities[paths[a]] for a in sc.fmus}, "tables": tables, "code": code}
        run_key = content_key(run_inputs)
        if len(spec.grids) > 1:
            # two grids may spell one run differently ({crack_percent = 0} and {spall_depth_um = 0}): run once
            if run_key in seen_runs:
                continue
            seen_runs.add(run_key)
        i += 1
        p = Point(index=i, values=values, labels=labels, name=name, text=text, base_dir=str(base_dir),
                  run_inputs=run_inputs, settings=dict(settings),
                  crack_percent=float(case.crack_percent) if case is not None else None, source=source,
                  label_units={a: _parameter_unit(descriptions[paths[a.split(".", 1)[0]]], a.split(".", 1)[1])
                               for a in spec.parameter_axes if a.split(".", 1)[0] in paths})
        p.run_key = run_key
        yield p


def _check_against_run(spec: SweepSpec, sc, checked_rates: set, record_lengths_s: list | None) -> None:
    """The analysis settings that depend on the run a point will produce, checked before anything runs:
    every record length within the logged duration, and the VMD settings (K and ``vmd_options``) by the
    VMD's own argument checks (:func:`cemg.analysis.vmd.vmd` on a short test tone at the run's sampling
    rate, once per rate: an initial centre frequency, in Hz, must lie below the run's Nyquist frequency)."""
    too_long = [T for T in record_lengths_s or [] if T > sc.duration_s * (1 + 1e-9)]
    if too_long:
        raise SweepSpecError(f"{spec.source}: analysis.record_lengths_s = {record_lengths_s} has "
                             f"{too_long} s, longer than the logged duration_s = {sc.duration_s:g} s of the run "
                             "([simulation] duration_s); allowed: 0 < T <= duration_s")
    fs = 1.0 / sc.step_s   # the master logs every communication step
    if not spec.chain or fs in checked_rates:
        return
    from cemg.analysis.pipeline import VMD_DEFAULTS
    from cemg.analysis.vmd import vmd

    options = {**VMD_DEFAULTS, **(spec.vmd_options or {}), "max_iter": 2}
    if "penalty_factor" in (spec.vmd_options or {}):   # the chain's convention (analyse_signal): one or the other
        options.pop("alpha")
    tone = np.sin(2 * np.pi * 0.05 * np.arange(512)) + 0.1 * np.sin(2 * np.pi * 0.21 * np.arange(512))
    try:
        vmd(tone, fs, K=spec.K, seed=0, **options)
    except (ValueError, TypeError) as exc:
        raise SweepSpecError(f"{spec.source}: analysis.vmd_options = {spec.vmd_options!r} (vmd_K = {spec.K}): "
                             f"{exc}") from None
    checked_rates.add(fs)


def noise_seed(point: Point, channel: str, snr_db: float, seed: int, measurement: str | None = None) -> int:
    """The seed of the noise of one analysis, drawn (numpy SeedSequence) from the seed index, the SNR, the
    channel name and the grid point's values, so that every point, channel and SNR gets its own noise.
    With the bare seed index every crack level would get the very same noise draw and a classifier could
    learn the draw instead of the crack. The data set's windows use the same seed, so a window row is the
    very noisy signal its features were computed from. ``measurement``: a measurement preset's name (its
    chain's noise, ``snr_db`` NaN), drawn apart from the white noise's and from every other preset's."""
    snr_code = int(round(snr_db * 100)) % 2 ** 32 if math.isfinite(snr_db) else 2 ** 32 - 1
    # a [[grid]] point with settings of its own (a longer run) is another point than the same values without
    doc = {"point": point.values, "channel": channel, **({"measurement": measurement} if measurement else {}),
           **({"settings": point.settings} if point.settings else {})}
    digest = hashlib.sha256(content_key(doc).encode()).digest()
    words = [int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4)]
    return int(np.random.SeedSequence([int(seed), snr_code, *words]).generate_state(1)[0])


@dataclass
class Task:
    """One analysis (or one window set, ``kind = "windows"``) of the plan."""
    kind: str
    point: Point
    snr_db: float
    seed: int
    channel: str | None      # None for a window set (all channels)
    inputs: dict = field(default_factory=dict)
    measurement: str = AWGN   # the white noise of the SNR axis, or a measurement preset's name (snr_db NaN)


def plan_tasks(spec: SweepSpec, points: Iterable[Point]) -> list[Task]:
    """Every analysis (and window set) of ``points``, in plan order."""
    of = task_planner(spec)
    return [t for p in points for t in of(p)]


def task_planner(spec: SweepSpec) -> Callable[[Point], list[Task]]:
    """A function point -> its analyses and window sets (settings and code versions computed once): per SNR
    of each channel's axis (:meth:`SweepSpec.snrs_for`) and seed, the chain's and the methods' tasks; then per
    channel, measurement preset (:meth:`SweepSpec.presets_for`) and seed, one methods task on the record as
    the preset's chain measures it (:func:`methods_task`)."""
    # once per plan: the versions come from importlib.metadata, which parsed each package's METADATA on every
    # call (5.98 ms an analysis, bench/bench_plan.py)
    code = _code_version("cemg.analysis", "cemg.study.sweep")
    windows_code = _code_version("cemg.analysis", "cemg.study.dataset")
    settings, methods_settings = spec.analysis_settings(), spec.methods_settings()
    preset_columns = {name: preset_column(spec, name) for name in spec.channels
                      if any(spec.presets_for(name, st) for st in spec.grid_settings)}
    logged_checked = []

    def role_of(name):
        from cemg.analysis import registry

        return registry.ChannelRole.of(name, where=f"{spec.source}: analysis.channels (with methods = true, named "
                                                   "by role) name")

    def methods_inputs(inputs, name, p):
        from cemg.analysis import registry

        return {**inputs, "artefact": "methods", "analysis": methods_settings,
                "record_lengths_s": spec.record_lengths_of(p.settings), "methods": registry.names(role_of(name))}

    def of(p: Point) -> list[Task]:
        tasks = []
        axes = {name: set(spec.snrs_for(name, p.settings)) for name in spec.channels}   # the point's grid's
        for snr in spec.snrs_of(p.settings):
            # the noise-free baseline (+inf dB) is deterministic: one seed is enough
            for seed in (spec.seeds if math.isfinite(snr) else spec.seeds[:1]):
                for name, col in spec.channels.items():
                    if snr not in axes[name]:
                        continue
                    inputs = {"artefact": "features", "run": p.run_key, "channel": name, "column": col,
                              "snr_db": snr, "seed": seed, "noise_seed": noise_seed(p, name, snr, seed),
                              "analysis": settings, "labels": p.labels, "code": code}
                    if spec.chain:
                        tasks.append(Task("features", p, snr, seed, name, inputs))
                    if spec.methods:   # the channel's name is its role; the registered methods are in the key
                        tasks.append(Task("methods", p, snr, seed, name, methods_inputs(inputs, name, p)))
                if spec.dataset is not None:
                    inputs = {"artefact": "windows", "run": p.run_key, "channels": spec.channels,
                              "angle_channel": spec.angle_channel, "snr_db": snr, "seed": seed,
                              "noise_seeds": {n: noise_seed(p, n, snr, seed) for n in spec.channels},
                              "dataset": {k: spec.dataset[k] for k in ("points_per_rev", "max_revolutions")},
                              "labels": p.labels, "code": windows_code}
                    tasks.append(Task("windows", p, snr, seed, None, inputs))
        if preset_columns and not logged_checked:   # every point logs the template's variables and the spec's
            _check_preset_columns_logged(spec, p, preset_columns)
            logged_checked.append(True)
        from cemg.analysis.sensors import PRESET_CHAINS

        for name, col in preset_columns.items():
            for preset in spec.presets_for(name, p.settings):
                for seed in spec.seeds:
                    # a preset's record is the run's record through the chain: its full parameters in the key
                    inputs = {"artefact": "features", "run": p.run_key, "channel": name, "column": col,
                              "snr_db": math.nan, "seed": seed, "noise_seed": noise_seed(p, name, math.nan, seed, preset),
                              "measurement": PRESET_CHAINS[preset].parameters(), "labels": p.labels, "code": code}
                    tasks.append(Task("methods", p, math.nan, seed, name, methods_inputs(inputs, name, p), preset))
        return tasks
    return of


def preset_column(spec: SweepSpec, channel: str) -> str:
    """The logged variable the measurement presets of ``channel`` read: the channel's own for a current; the
    acceleration ``<alias>.a_yp`` (m/s^2) of the vibration channel's FMU for an accelerometer
    (:data:`cemg.study.sweep_spec.PRESET_QUANTITY`)."""
    from cemg.study.channels import alias_of
    from cemg.study.sweep_spec import PRESET_QUANTITY

    col = spec.channels[channel]
    return col if PRESET_QUANTITY.get(channel) == "current" else f"{alias_of(col)}.{ACCELERATION_VARIABLE}"


def _check_preset_columns_logged(spec: SweepSpec, p: Point, columns: dict) -> None:
    """Refuse, before anything runs, a preset whose variable the point's run does not log (the scenario's
    [log] variables) or whose DAQ cannot sample the run's rate (the master logs every communication step,
    ``1 / step_s``), in one line naming the spec, the key and the variable or the rates."""
    from cemg.analysis.sensors import PRESET_CHAINS

    doc = tomllib.loads(p.text)
    logged = set(doc.get("log", {}).get("variables", []))
    step = doc.get("simulation", {}).get("step_s")
    for name, col in columns.items():
        key = f"noise.presets.{name} = {list(spec.presets_for(name))}"
        if col not in logged:
            raise SweepSpecError(f"{spec.source}: {key} read {col!r} (an accelerometer measures the acceleration, "
                                 f"m/s^2), which the scenario {spec.scenario!r} does not log; add it to its [log] "
                                 "variables")
        for preset in spec.presets_for(name) if isinstance(step, (int, float)) and step > 0 else ():
            try:
                PRESET_CHAINS[preset].daq.rate_ratio(1.0 / step)
            except ValueError as exc:
                raise SweepSpecError(f"{spec.source}: {key}: {preset!r} cannot measure the run's record "
                                     f"([simulation] step_s = {step:g} s): {exc}") from None


# ------------------------------------------------------------------------------------ tasks (workers)

@dataclass(frozen=True)
class FailedPoint:
    """A grid point whose simulation failed (a crash, a hang stopped by the wall-clock limits, an FMU error):
    its name, the one-line reason (the FMU, the signal or exit code and the simulated time, as the supervised
    run reports them) and the results file holding the rows logged before it (status ``failed``), or None."""
    name: str
    error: str
    results_path: str | None = None
    rows: int = 0

    def line(self) -> str:
        kept = f"; {self.rows} rows kept in {self.results_path} (status failed)" if self.results_path else \
            "; no rows were written"
        return f"{self.name}: {self.error}{kept}"


class _PointFailed(CemgError):
    """Raised inside the cache's write callback so that the cache stores nothing; carries the record."""

    def __init__(self, failed: FailedPoint):
        super().__init__(failed.line())
        self.failed = failed


def _failure_record(cache: ArtefactCache, stem: str, key: str) -> Path:
    """Where a failed point's record lies: ``<cache>/failed/<stem>_<key[:16]>.json`` (the results file beside
    it, ``.parquet``), keyed like its run, so a changed scenario, FMU or code is a new point."""
    return cache.path("failed", stem, key, ".json")


def _known_failure(cache: ArtefactCache, stem: str, key: str) -> FailedPoint | None:
    import json

    try:
        return FailedPoint(**json.loads(_failure_record(cache, stem, key).read_text()))
    except (OSError, ValueError, TypeError):
        return None


def _record_failure(cache: ArtefactCache, stem: str, key: str, exc: Exception) -> FailedPoint:
    """Keep a failed run's rows (``exc.results_path``, status ``failed``) and its reason in ``failed/``."""
    import json

    from cemg.cosim.results import read_metadata

    record = _failure_record(cache, stem, key)
    record.parent.mkdir(parents=True, exist_ok=True)
    written, rows, error = None, 0, str(exc)
    part = getattr(exc, "results_path", None)
    if part is not None and Path(part).is_file():
        meta = read_metadata(part)
        rows, error = int(meta["rows"]), meta.get("error") or error
        written = record.with_suffix(".parquet")
        os.replace(part, written)
    failed = FailedPoint(stem, error.splitlines()[0] if error else type(exc).__name__,
                         str(written) if written else None, rows)
    write_atomic(record, lambda p: p.write_text(json.dumps(failed.__dict__, indent=1)))
    return failed


def simulate_task(cache_root: str, stem: str, text: str, base_dir: str, run_inputs: dict,
                  source: str | None = None, retry_failed: bool = False) -> dict:
    """Run one point's scenario into the cache (reused when there); returns its path and whether it ran.
    ``source`` names the scenario in the master's messages and the results' ``scenario_file``: the spec
    file and the point (a point's scenario is made in memory, never read from a file of its own).

    The run is supervised (``run_scenario(isolate=True)``, :mod:`cemg.cosim.isolate`): an FMU that crashes
    (segmentation fault, ``abort()``, ``exit()``) or hangs past ``[simulation] max_step_wall_s`` /
    ``max_wall_s`` ends its own child process, never the worker. Such a failure (any :class:`CemgError` of
    the run but an interruption) is a bad point, not a task error: it is recorded in ``<cache>/failed/`` with
    the rows logged before it, and ``{"path": None, "failed": FailedPoint}`` is returned, so that Dask does not
    retry it; a later sweep returns the record without running the point again unless ``retry_failed``."""
    from cemg.cosim.cosim_master import RunInterrupted, run_scenario
    from cemg.cosim.observers import ParquetObserver
    from cemg.cosim.scenario import parse_scenario

    cache = ArtefactCache(cache_root)
    key = content_key(run_inputs)
    if not retry_failed:
        known = _known_failure(cache, stem, key)
        if known is not None:
            return {"path": None, "computed": False, "failed": known}

    def write(tmp: Path):
        sc = parse_scenario(text, source=source or f"sweep point {stem}", base_dir=base_dir)
        try:
            # the file only (observers given): the rows are not handed back to this process
            run_scenario(sc, progress=False, isolate=True, observers=[ParquetObserver(tmp)])
        except RunInterrupted:
            raise
        except CemgError as exc:
            raise _PointFailed(_record_failure(cache, stem, key, exc)) from None

    try:
        path, computed = cache.ensure("runs", stem, ".parquet", run_inputs, write)
    except _PointFailed as exc:
        return {"path": None, "computed": True, "failed": exc.failed}
    record = _failure_record(cache, stem, key)   # a retried point that now runs: its old failure goes
    for old in (record, record.with_suffix(".parquet")):
        old.unlink(missing_ok=True)
    return {"path": str(path), "computed": computed}


def _columns_of(run_path: str, columns: list) -> tuple:
    from cemg.cosim.results import read_metadata, read_results

    have = set(read_metadata(run_path)["columns"])
    return read_results(run_path, columns=[c for c in dict.fromkeys(columns) if c in have])


def _record_of(run: dict, inputs: dict, crack_percent) -> tuple:
    """(signal, angle, sampling rate Hz, mesh order, results metadata) of one task's channel, checked: the
    channel and the angle were logged, and the FMU simulated the crack the point is labelled with."""
    from cemg.analysis.sampling import sampling_rate
    from cemg.cosim.results import read_metadata
    from cemg.study.channels import channels_of_results, mesh_order_of

    a = inputs["analysis"]
    col, angle = inputs["column"], a["angle_channel"]
    crack_channel = channels_of_results(read_metadata(run["path"])).crack_level
    df, meta = _columns_of(run["path"], [col, angle, *([crack_channel] if crack_channel else [])])
    for c in (col, angle):
        if c not in df:
            raise ValueError(f"{run['path']}: channel {c!r} was not logged")
    if crack_percent is not None and crack_channel in df:
        crack_fmu = float(df[crack_channel].iloc[0])   # what the FMU simulated, not what the label says
        if abs(crack_fmu - crack_percent) > 1e-9:
            raise ValueError(f"{run['path']}: the GearPair FMU simulated a {crack_fmu:g} % crack (its "
                             f"table's header) but the case is labelled {crack_percent:g} %")
    order = a["mesh_order"] if a["mesh_order"] is not None else mesh_order_of(meta, angle.split(".")[0])
    return df[col].to_numpy(), df[angle].to_numpy(), sampling_rate(df["time"].to_numpy()), order, meta


#: the terminal phase voltages InductionMotorV logs (V): what a voltage sensor at the motor sees, so that
#: ``v - R_s i`` is the stator's own EMF (fmu/InductionMotorV/model.c)
TERMINAL_VOLTAGES = ("v_as_t", "v_bs_t", "v_cs_t")


def _phases_of(run_path: str, meta: dict, column: str) -> tuple:
    """(phases, R_s ohm, P): :func:`_read_phases` once per run file and channel in a worker (the tasks of one
    point come one after another: each read, and the internal supply's three cosines, cost a tenth of a
    current task). The arrays are read-only, so no task can change what the next one reads."""
    st = Path(run_path).stat()
    return _cached_phases(str(run_path), column, st.st_mtime_ns, st.st_size, json.dumps(meta, sort_keys=True,
                                                                                        default=str))


@lru_cache(maxsize=1)
def _cached_phases(run_path: str, column: str, mtime_ns: int, size: int, meta_json: str) -> tuple:
    phases, r_s, poles = _read_phases(run_path, json.loads(meta_json), column)
    if phases is not None:
        for v in phases.values():
            v.setflags(write=False)
    return phases, r_s, poles


def _read_phases(run_path: str, meta: dict, column: str) -> tuple:
    """(phases, R_s ohm, P) of a current channel ``column`` ("alias.i_as"): the phase records of its motor FMU
    as the run logged them, for :func:`cemg.analysis.pipeline.analyse_methods`; ``(None, None, None)`` where the
    run cannot give them (never a guess: the three-phase methods then give NaN).

    The currents ``i_as``, ``i_bs`` must both be logged (``i_cs = -(i_as + i_bs)``, a star winding). The
    voltages: a motor with an internal supply (parameters ``V_ll``, ``f_s``, no ``v_as`` input; the FMU
    ``InductionMotor``) is fed :func:`cemg.analysis.park.balanced_supply` at the logged instants, the very
    formula its model.c integrates; a motor fed through inputs (``InductionMotorV``) gives its logged terminal
    voltages :data:`TERMINAL_VOLTAGES`, else none (then only the Park modulus is finite). ``R_s`` and ``P``
    are the motor's recorded parameter values."""
    from cemg.analysis.method_record import PHASE_CURRENTS, PHASE_VOLTAGES
    from cemg.analysis.park import balanced_supply
    from cemg.cosim.results import read_metadata
    from cemg.study.channels import _recorded_values, alias_of

    alias = alias_of(column)
    values = _recorded_values(meta, alias)
    have = set(read_metadata(run_path)["columns"])
    currents = [f"{alias}.{n}" for n in PHASE_CURRENTS[:2]]
    if not all(c in have for c in currents):
        return None, None, None
    fed = _voltage_fed(meta, alias)
    terminals = [f"{alias}.{n}" for n in TERMINAL_VOLTAGES]
    internal = {"V_ll", "f_s"} <= set(values) and not fed
    read = currents + (terminals if not internal and all(c in have for c in terminals) else [])
    df, _ = _columns_of(run_path, read)
    phases = {n: df[c].to_numpy() for n, c in zip(PHASE_CURRENTS, currents)}
    if internal:
        phases.update(zip(PHASE_VOLTAGES, balanced_supply(df["time"].to_numpy(), values["V_ll"], values["f_s"])))
    elif len(read) > 2:
        phases.update({n: df[c].to_numpy() for n, c in zip(PHASE_VOLTAGES, terminals)})
    r_s, poles = values.get("R_s"), values.get("P")
    return phases, None if r_s is None else float(r_s), None if poles is None else int(poles)


def _voltage_fed(meta: dict, alias: str) -> bool:
    """Whether the run's motor FMU ``alias`` is fed its phase voltages by another FMU or an input table (a drive,
    a grid) rather than making its own supply."""
    return any(t.split(" -> ")[-1] == f"{alias}.v_as" for t in meta.get("connections", [])) or \
        "v_as" in (meta.get("fmus", {}).get(alias, {}).get("inputs") or {})


def _supply_freq(meta: dict, column: str, phases: dict | None, fs: float) -> float:
    """The supply frequency MCSA reads the current's sidebands around, Hz: the motor's own ``f_s`` where it
    makes its supply (an internal sinusoid at exactly that frequency), else, where a drive or a grid FMU feeds it,
    the fundamental of the logged phase currents (:func:`cemg.analysis.park.fundamental_frequency`: a
    field-oriented drive runs at the speed's frequency plus the slip's, 2 Hz at rated load, which the motor's
    hold frequency ``f_s`` does not know)."""
    from cemg.analysis.park import fundamental_frequency
    from cemg.study.channels import _recorded_values, alias_of, supply_freq_of

    alias = alias_of(column)
    fed = _voltage_fed(meta, alias)
    if fed and phases is not None and {"i_as", "i_bs"} <= set(phases):
        i_a, i_b = phases["i_as"], phases["i_bs"]
        return fundamental_frequency(i_a, i_b, phases.get("i_cs", -(i_a + i_b)), fs)
    if fed and "f_s" not in _recorded_values(meta, alias):
        raise ValueError(f"results of {meta.get('scenario_file', '?')}: the motor {alias!r} is fed by another FMU "
                         "and its phase currents i_as, i_bs are not logged: no supply frequency to read")
    return supply_freq_of(meta, alias)


def _label(table: pd.DataFrame, inputs: dict) -> pd.DataFrame:
    """The task's SNR, seed index, signal, labels and run key as columns of its table."""
    table["snr_db"] = inputs["snr_db"]   # +inf: the noise-free baseline
    table["noise_seed"] = table["seed"]
    table["seed"] = int(inputs["seed"])   # the sweep's seed index; the noise itself comes from noise_seed
    table.insert(0, "signal", inputs["column"])
    for k, v in reversed(list(inputs["labels"].items())):
        table.insert(0, k, v)
    table["run_key"] = inputs["run"][:16]
    return table


def analyse_task(cache_root: str, stem: str, run: dict, inputs: dict, crack_percent) -> dict:
    """One (point, channel, SNR, seed): noise -> VMD -> TSA -> LE, CD, indicators
    (:func:`cemg.analysis.pipeline.analyse_signal`), one CSV table with the labels and settings as columns."""
    def write(tmp: Path):
        from cemg.analysis.pipeline import analyse_signal

        a = inputs["analysis"]
        x, angle, fs, order, _ = _record_of(run, inputs, crack_percent)
        snr = inputs["snr_db"]
        table = analyse_signal(x, fs, angle, snr_db=snr if math.isfinite(snr) else None, seed=inputs["noise_seed"],
                               snr_reference=a["snr_reference"], K=a["K"], vmd_options=a["vmd_options"],
                               points_per_rev=a["points_per_rev"], channel=inputs["channel"], mesh_order=order)
        _label(table, inputs).to_csv(tmp, index=False)

    path, computed = ArtefactCache(cache_root).ensure("features", stem, ".csv", inputs, write)
    return {"path": str(path), "computed": computed}


def methods_task(cache_root: str, stem: str, run: dict, inputs: dict, crack_percent) -> dict:
    """One (point, channel, SNR or measurement preset, seed): the diagnosis methods beside LE/CD
    (:func:`cemg.analysis.pipeline.analyse_methods`: TSA indicators and orders, envelope orders, MCSA for a
    current), one row per record length of ``record_lengths_s`` (the first T seconds of the run; None: the
    whole run).

    On the SNR axis (``measurement`` "awgn"): white noise with the same noise seed as the chain, so on the very
    noisy record the chain sees; the noise of a shorter record is drawn afresh from the same seed and scaled
    to the SNR of that record. With a measurement preset (``inputs["measurement"]``, the chain's parameters):
    the whole run's record as the chain measures it (:func:`measured_record`), no noise added, and its first
    T seconds; the rows carry the chain's SNR of that record both ways (``snr_as_given_db``,
    ``snr_fluctuating_db``), ``snr_db`` NaN. Every row: ``measurement``, ``n_clipped`` (samples of the measured run the DAQ
    clipped) and ``awgn_equivalent_*_db``, the SNR at which white noise at the run's rate would give the same
    noise density in the record's band (the row's own SNR on the SNR axis)."""
    def write(tmp: Path):
        from cemg.analysis.pipeline import analyse_methods
        from cemg.analysis.method_record import PHASE_CURRENTS
        from cemg.analysis.noise import snr_both_ways
        from cemg.analysis.registry import ChannelRole

        a = inputs["analysis"]
        x, angle, fs, order, meta = _record_of(run, inputs, crack_percent)
        role = ChannelRole.of(inputs["channel"])   # declared by the spec's channel name, never guessed
        phases, r_s, poles = (_phases_of(run["path"], meta, inputs["column"]) if role is ChannelRole.CURRENT
                              else (None, None, None))
        f_s = _supply_freq(meta, inputs["column"], phases, fs) if role is ChannelRole.CURRENT else None
        variable = inputs["column"].split(".", 1)[-1]
        x_phase = variable if variable in PHASE_CURRENTS else None
        chain = inputs.get("measurement")
        snr = inputs["snr_db"]
        if chain is not None:
            m = measured_record(x, angle, fs, chain, seed=inputs["noise_seed"], phases=phases, x_phase=x_phase)
            x, angle, fs, phases = m["values"], m["angle"], m["fs_hz"], m["phases"]
        rows = []
        for T in inputs["record_lengths_s"] or [None]:
            n = x.size if T is None else int(round(T * fs))
            if n > x.size:
                raise ValueError(f"{run['path']}: record length {T} s is longer than the logged "
                                 f"{x.size / fs:g} s (analysis.record_lengths_s)")
            cut = None if phases is None else {k: v[:n] for k, v in phases.items()}
            row = analyse_methods(x[:n], fs, angle[:n], snr_db=snr if math.isfinite(snr) else None,
                                  seed=inputs["noise_seed"], snr_reference=a["snr_reference"],
                                  mesh_order=order, supply_freq_hz=f_s, channel=inputs["channel"],
                                  role=role, methods=inputs["methods"], points_per_rev=a["points_per_rev"],
                                  phases=cut, x_phase=x_phase, r_s_ohm=r_s, poles=poles)
            offset = 0.0
            if chain is None:
                row["measurement"], row["n_clipped"] = AWGN, 0
            else:   # the chain's own noise on this record, against its clean part through the chain's linear part
                both = snr_both_ways(m["reference"][:n], x[:n])
                row["snr_as_given_db"], row["snr_fluctuating_db"] = both["as_given_db"], both["fluctuating_db"]
                row["measurement"], row["n_clipped"] = chain["name"], int(m["n_clipped"])
                offset = m["rate_offset_db"]
            for ref in ("as_given", "fluctuating"):
                row[f"awgn_equivalent_{ref}_db"] = row[f"snr_{ref}_db"] - offset
            rows.append(row)
        _label(pd.concat(rows, ignore_index=True), inputs).to_csv(tmp, index=False)

    path, computed = ArtefactCache(cache_root).ensure("methods", stem, ".csv", inputs, write)
    return {"path": str(path), "computed": computed}


def measured_record(x, angle, fs_hz: float, chain: dict, *, seed: int, phases: dict | None = None,
                    x_phase: str | None = None) -> dict:
    """A run's record ``x`` (sampled at ``fs_hz``) as the measurement chain ``chain`` (the parameters of a
    :data:`cemg.analysis.sensors.PRESET_CHAINS` entry, by its name) measures it:
    :func:`cemg.analysis.sensors.measure` with ``seed``, at the DAQ's rate. Returns a dict: ``values`` (the
    measured record), ``reference`` (its clean part through the chain's linear part), ``n_clipped`` (samples
    of the whole measured run the DAQ clipped, :attr:`cemg.analysis.sensors.Record.n_clipped`), ``fs_hz``,
    ``rate_offset_db`` (``10 log10(fs_in / fs_out)``), ``angle`` (rad, the shaft angle at the measured
    instants) and ``phases``.

    The measured record's sample ``k`` lies at ``k / fs_out`` from ``x[0]`` (:attr:`Record.time_s`): the angle
    is interpolated linearly to those instants (it is smooth and monotone: at 100 kHz the linear interpolation
    error of a 25 Hz rotation is below 1e-9 rad), and samples past the run's last instant are dropped, so no
    angle is extrapolated. ``phases`` (a current's stator records): each other phase current through its own
    sensor of the same chain, its noise from ``SeedSequence(seed, spawn_key=(k + 1,))`` (k the phase's index,
    as :func:`cemg.analysis.current_methods.noisy_phases` draws it), the channel's own phase ``x_phase`` the
    measured ``values`` themselves; the voltages (V, the supply's, known far better than the fault's
    sidebands) through the DAQ's linear part only (its anti-alias filter and decimation: the same instants and
    the same filter delay as the currents)."""
    from cemg.analysis.method_record import PHASE_CURRENTS
    from cemg.analysis.sensors import preset_chain

    c = preset_chain(chain["name"])
    if c.parameters() != chain:
        raise ValueError(f"measurement preset {chain['name']!r}: its parameters changed since the task was planned")
    rec = c.measure(x, fs_hz, seed=seed)
    fs_out = rec.fs_hz
    t_in = np.arange(len(x)) / fs_hz
    n = min(rec.values.size, int(math.floor(t_in[-1] * fs_out * (1 + 1e-12))) + 1)
    t_out = np.arange(n) / fs_out
    out = {"values": rec.values[:n], "reference": rec.reference[:n], "n_clipped": rec.n_clipped, "fs_hz": fs_out,
           "rate_offset_db": rec.rate_offset_db, "angle": np.interp(t_out, t_in, np.asarray(angle, dtype=float)),
           "phases": None}
    if phases is not None:
        measured = {}
        for name, v in phases.items():
            if name == x_phase:
                measured[name] = out["values"]
            elif name in PHASE_CURRENTS:
                k = PHASE_CURRENTS.index(name)
                measured[name] = c.measure(v, fs_hz, seed=np.random.SeedSequence(seed, spawn_key=(k + 1,))).values[:n]
            else:
                measured[name] = c.daq.resample(v, fs_hz)[:n]
        out["phases"] = measured
    return out


def windows_task(cache_root: str, stem: str, run: dict, inputs: dict) -> dict:
    from cemg.study.dataset import write_windows

    path, computed = ArtefactCache(cache_root).ensure(
        "windows", stem, ".parquet", inputs, lambda tmp: write_windows(tmp, run["path"], inputs))
    return {"path": str(path), "computed": computed}


# ------------------------------------------------------------------------------------------ execution

@dataclass
class SweepResult:
    output_dir: Path
    features: pd.DataFrame
    runs: dict                 # point index -> run path
    points: list
    counts: dict               # artefact kind -> {"computed": n, "reused": n}
    artefacts: dict            # artefact kind -> the cached files this sweep used, in plan order
    written: dict = field(default_factory=dict)
    methods: pd.DataFrame = field(default_factory=pd.DataFrame)   # the methods rows (empty without methods)
    failed: list = field(default_factory=list)   # FailedPoint of each point whose simulation failed, plan order


def check_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
    """Refuse an address where no Dask scheduler answers within ``timeout_s`` (s), in one line. Dask's own
    Client waits out its connection timeout on a server that accepts and stays silent (an HTTP server: 200 s
    with no output), and a server that answers with other bytes makes it read their first bytes as a frame
    length (``Unable to allocate 3.07 EiB``). Here one connection, Dask's handshake and the scheduler's
    ``identity`` call run in a thread of their own under one overall timeout, and anything but a scheduler's
    reply is the error."""
    import asyncio
    import threading

    result = {}

    async def identity():
        from distributed.comm import connect

        comm = await connect(address, timeout=timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    def probe():
        try:
            result["reply"] = asyncio.run(asyncio.wait_for(identity(), timeout_s))
        except BaseException as exc:   # MemoryError: garbage read as a frame length; anything else: no scheduler
            result["error"] = exc

    t = threading.Thread(target=probe, name="cemg-scheduler-probe", daemon=True)
    t.start()
    t.join(timeout_s + 2.0)
    reply = result.get("reply")
    if isinstance(reply, dict) and reply.get("type") == "Scheduler":
        return
    exc = result.get("error")
    why = ("no answer" if t.is_alive() or isinstance(exc, (TimeoutError, asyncio.TimeoutError)) else
           f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}" if exc is not None else
           f"it answered {str(reply)[:80]!r}, not as a Dask scheduler")
    raise SweepError(f"--scheduler {address}: no Dask scheduler answered within {timeout_s:g} s ({why}); start one "
                     "with `dask scheduler` or check the address (--scheduler-timeout S waits longer)")


def _client(scheduler: str | None, workers: int | None, timeout_s: float = SCHEDULER_TIMEOUT_S):
    """A dask.distributed Client: of the cluster at ``scheduler``, or of an embedded LocalCluster of
    ``workers`` processes with one thread each (the processes are what uses the cores; each numerical
    library is held to one thread so that N processes use N cores)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        check_scheduler(scheduler, timeout_s)
        try:
            return Client(scheduler, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"no Dask scheduler reachable at {scheduler} ({exc})") from None
    for var in THREAD_ENV:
        os.environ.setdefault(var, "1")
    n = workers or min(2, os.cpu_count() or 1)
    # bound to 127.0.0.1; the scheduler's HTTP server (dashboard, health) on a free port, not the default 8787
    # that another user's cluster may hold
    with dask.config.set(EMBEDDED_DASK_CONFIG):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               silence_logs=40, dashboard_address="127.0.0.1:0")
    return Client(cluster)


def _stem(task: Task) -> str:
    what = task.channel if task.kind != "windows" else "windows"
    how = f"snr{task.snr_db:+g}" if task.measurement == AWGN else task.measurement
    return f"{task.point.name}_{what}_{how}_seed{task.seed}"


def _submit_args(root: str, t: Task) -> tuple:
    """(function, arguments after the run's result) of a task."""
    if t.kind in ("features", "methods"):
        fn = analyse_task if t.kind == "features" else methods_task
        return fn, (root, _stem(t), t.inputs, t.point.crack_percent)
    return windows_task, (root, _stem(t), t.inputs)


def _not_run(tasks: list, js) -> list:
    """The error lines of the tasks left out because their simulation failed."""
    return [f"{_stem(tasks[j])}: not run, its simulation failed" for j in js]


@dataclass
class _Ledger:
    """One sweep's bookkeeping, shared by both executors: what was planned (in plan order), what finished,
    the bad points (a simulation that failed: its tasks are not run) and the task errors."""
    points: list = field(default_factory=list)
    tasks: list = field(default_factory=list)
    by_point: dict = field(default_factory=dict)       # point index -> range of its task indices
    run_results: dict = field(default_factory=dict)    # point index -> simulate_task's result
    task_results: dict = field(default_factory=dict)   # task index -> its result
    failed: dict = field(default_factory=dict)         # point index -> FailedPoint
    errors: list = field(default_factory=list)

    def add(self, point: Point, tasks: list) -> None:
        self.points.append(point)
        self.by_point[point.index] = range(len(self.tasks), len(self.tasks) + len(tasks))
        self.tasks += tasks

    def simulated(self, i: int, result=None, error: BaseException | None = None) -> range:
        """Book a simulation's end; returns the indices of the tasks to submit now (none after a failure)."""
        if error is None and result.get("failed") is None:
            self.run_results[i] = result
            return self.by_point[i]
        if error is None:
            self.failed[i] = result["failed"]
        else:   # not the point's own failure (a worker lost, a full disk): a task error, retried on a rerun
            self.errors += [f"{self.points[i].name}: {error}", *_not_run(self.tasks, self.by_point[i])]
        return range(0)

    def finished(self, j: int, result=None, error: BaseException | None = None) -> None:
        if error is None:
            self.task_results[j] = result
        else:
            self.errors.append(f"{_stem(self.tasks[j])}: {error}")

    def good(self) -> tuple:
        """(points, tasks, run results, task results) of the points that ran, in plan order."""
        points = [p for p in self.points if p.index in self.run_results]
        js = [j for p in points for j in self.by_point[p.index]]
        return (points, [self.tasks[j] for j in js], [self.run_results[p.index] for p in points],
                [self.task_results.get(j) for j in js])


class _Completed:
    """``concurrent.futures`` futures in the order they finish, with futures added while it is iterated (what
    ``distributed.as_completed`` does for Dask's)."""

    def __init__(self):
        self.pending = set()

    def add(self, future) -> None:
        self.pending.add(future)

    def __iter__(self):
        from concurrent.futures import FIRST_COMPLETED, wait

        while self.pending:
            done, _ = wait(self.pending, return_when=FIRST_COMPLETED)
            for f in done:
                self.pending.discard(f)
                yield f


def _drive(plan: Iterator, root: str, submit, completed, window: int, progress: bool,
           retry_failed: bool) -> _Ledger:
    """Run a lazily planned sweep: at most ``window`` simulations submitted ahead of those finished (the next
    point is planned when one finishes), and a point's tasks submitted when its simulation is done, with the
    run's result (a path) as a plain argument. ``submit(fn, *args, key=(kind, inputs), priority=n)`` returns
    a future, ``completed`` yields the finished ones (and takes new ones with ``add``)."""
    from tqdm.auto import tqdm

    ledger, jobs = _Ledger(), {}
    with tqdm(total=0, desc="sweep", disable=not progress, unit="task") as bar:
        def submit_point() -> bool:
            item = next(plan, None)
            if item is None:
                return False
            p, tasks = item
            ledger.add(p, tasks)
            bar.total += 1 + len(tasks)
            bar.refresh()
            f = submit(simulate_task, root, p.name, p.text, p.base_dir, p.run_inputs, p.source, retry_failed,
                       key=("simulate", p.run_inputs), priority=2)
            jobs[f] = ("run", p.index)
            completed.add(f)
            return True

        while len(jobs) < window and submit_point():
            pass
        for fut in completed:
            kind, i = jobs.pop(fut)
            bar.update(1)
            try:
                result, error = fut.result(), None
            except Exception as exc:   # a task's own exception, or the executor's (a worker lost)
                result, error = None, exc
            if kind == "task":
                ledger.finished(i, result, error)
                continue
            js = ledger.simulated(i, result, error)
            bar.update(len(ledger.by_point[i]) - len(js))
            for j in js:
                t = ledger.tasks[j]
                fn, (root_, stem, *rest) = _submit_args(root, t)
                f = submit(fn, root_, stem, result, *rest, key=(t.kind, t.inputs), priority=int(t.kind == "features"))
                jobs[f] = ("task", j)
                completed.add(f)
            submit_point()
    return ledger


def _run_dask(root: str, plan: Iterator, scheduler, workers, progress, timeout_s: float = SCHEDULER_TIMEOUT_S,
              retry_failed: bool = False) -> _Ledger:
    """The plan on Dask. Without a dependency on their simulation the analyses are queued on the scheduler
    and handed to whichever worker frees up first (Dask's root-task queuing); as dependents of the simulation
    they would be placed on the worker that holds it, up front, and left to work stealing to even out, so that
    one worker could still be busy while the other idled at the end. Analyses before the shorter methods and
    window tasks (``priority``), so the short ones fill the end."""
    from distributed import as_completed

    client = _client(scheduler, workers, timeout_s)
    try:
        # task keys: the artefact's key and the cache folder (two sweeps on one cluster with different caches
        # must not share a task)
        def submit(fn, *args, key, priority):
            kind, inputs = key
            return client.submit(fn, *args, key=f"{kind}-{content_key({'cache': root, 'inputs': inputs})[:16]}",
                                 retries=RETRIES, pure=False, priority=priority)

        threads = sum(client.nthreads().values()) or 1
        return _drive(plan, root, submit, as_completed(), 2 * threads, progress, retry_failed)
    finally:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None:
            cluster.close()


def _run_pool(root: str, plan: Iterator, workers, progress, retry_failed: bool = False) -> _Ledger:
    """The same tasks on a plain ``concurrent.futures`` process pool (the reference the bench compares Dask
    with)."""
    from concurrent.futures import ProcessPoolExecutor

    for var in THREAD_ENV:
        os.environ.setdefault(var, "1")
    n = workers or min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=n) as pool:
        return _drive(plan, root, lambda fn, *args, key, priority: pool.submit(fn, *args), _Completed(), 2 * n,
                      progress, retry_failed)


def iter_plan(spec: SweepSpec, cache: ArtefactCache) -> Iterator[tuple[Point, list[Task]]]:
    """(point, its tasks), one point at a time: what the executors consume as they submit."""
    tasks_of = task_planner(spec)
    for p in iter_points(spec, cache):
        yield p, tasks_of(p)


def execute(spec: SweepSpec, cache_root: Path, *, scheduler: str | None = None, workers: int | None = None,
            progress: bool = True, backend: str = "dask", scheduler_timeout_s: float = SCHEDULER_TIMEOUT_S,
            retry_failed: bool = False):
    """Plan the sweep and run its tasks (``backend``: ``"dask"``, or ``"pool"``, a plain process pool, for
    comparison). The first point is planned (and checked) before the cluster starts, the others as the
    sweep goes. Returns (points, tasks, run results, task results, counts, failed points) where the first
    four are of the points that ran, and the failed points (:class:`FailedPoint`, in plan order) are left out
    of them; raises :class:`SweepError` when a task failed or every point did."""
    if backend not in ("dask", "pool"):
        raise ValueError(f"execute: backend = {backend!r}; allowed 'dask', 'pool'")
    cache = ArtefactCache(cache_root)
    cache.root.mkdir(parents=True, exist_ok=True)
    plan = iter_plan(spec, cache)
    plan = itertools.chain([next(plan)], plan)   # a grid has at least one point (sweep_spec checks)
    root = str(cache.root.resolve())
    if backend == "dask":
        ledger = _run_dask(root, plan, scheduler, workers, progress, scheduler_timeout_s, retry_failed)
    else:
        ledger = _run_pool(root, plan, workers, progress, retry_failed)
    failed = [ledger.failed[i] for i in sorted(ledger.failed)]
    n_tasks = len(ledger.points) + len(ledger.tasks)
    if ledger.errors:
        raise SweepError(f"{len(ledger.errors)} of {n_tasks} task(s) failed (upstream failures included); rerun "
                         f"to retry them. First: {ledger.errors[0]}")
    if failed and len(failed) == len(ledger.points):
        raise SweepError(f"every one of the {len(failed)} grid point(s) failed (records in {cache.root / 'failed'}; "
                         f"--retry-failed runs them again): " + "; ".join(f.line() for f in failed))
    points, tasks, run_results, task_results = ledger.good()
    counts = {}
    for kind, res in [("runs", r) for r in run_results] + [(t.kind, r) for t, r in zip(tasks, task_results)]:
        c = counts.setdefault(kind, {"computed": 0, "reused": 0})
        c["computed" if res["computed"] else "reused"] += 1
    return points, tasks, run_results, task_results, counts, failed


def _folder(path: Path, what: str) -> None:
    """Refuse a folder path that is an existing file, or that lies under one."""
    for p in (path, *path.parents):
        if p.exists() and not p.is_dir():
            raise SweepSpecError(f"{what} = {path}: {p} is an existing file, not a folder; give a folder")
        if p.exists():
            return


def preflight(spec: SweepSpec, output_dir: Path, cache_root: Path, *, max_points: int | None = None,
              report: bool = True, output_flag: str = "[output] dir") -> None:
    """What can be checked before the first simulation, each a one-line error: the grid's size (counted,
    before anything is planned), the spec's settings (:func:`cemg.study.sweep_spec.check_spec`), the grid a
    methods-only sweep's map needs (with ``report``), and the output and cache folders."""
    if max_points is not None and (isinstance(max_points, bool) or not isinstance(max_points, int)
                                   or max_points < 1):
        raise SweepSpecError(f"{spec.source}: --max-points = {max_points!r} must be a positive integer")
    check_size(spec, max_points)
    check_spec(spec)
    if report:
        check_map_grid(spec)
    where = f"{spec.source}: " if output_flag == "[output] dir" else ""
    _folder(Path(output_dir), f"{where}{output_flag}")
    if Path(cache_root) != Path(output_dir):
        _folder(Path(cache_root), "--cache")


def collect_features(tasks: list[Task], task_results: list[dict], kind: str = "features") -> pd.DataFrame:
    """The rows of every analysis of one kind (``"features"`` or ``"methods"``), in plan order, as one table
    (empty when the sweep has none)."""
    # run_key is hex text: read as numbers, "089737498623e804" would become +inf (and a mixed column)
    tables = [pd.read_csv(r["path"], dtype={"run_key": str}) for t, r in zip(tasks, task_results) if t.kind == kind]
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame()


def run_sweep(spec: SweepSpec | str | Path, *, output_dir: str | Path | None = None,
              cache_dir: str | Path | None = None, scheduler: str | None = None, workers: int | None = None,
              progress: bool = True, report: bool = True, backend: str = "dask", max_points: int | None = None,
              scheduler_timeout_s: float = SCHEDULER_TIMEOUT_S, retry_failed: bool = False) -> SweepResult:
    """Run (or resume) a sweep: the artefacts in the cache (default: the output folder), and in the output
    folder ``features.parquet`` (every feature row with its labels and settings), ``dataset.parquet``
    (when the spec has a [dataset]), ``report.md`` and ``figures/``.

    Before anything is planned or run (:func:`preflight`): the grid's size against ``max_points``
    (default :data:`cemg.study.sweep_spec.MAX_POINTS`), the spec's settings, the output and cache folders,
    and ``scheduler`` (a Dask scheduler must answer within ``scheduler_timeout_s``); while planning, every
    point against the run it will produce (record lengths, VMD settings).

    A point whose simulation fails (a crashing or hanging FMU, an FMU error) fails only its own tasks: the
    sweep finishes the others, lists the bad points in ``failed`` and in ``report.md``, and keeps each one's
    record and logged rows in ``<cache>/failed/``; a later sweep does not run a known-bad point again unless
    ``retry_failed``."""
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    out = Path(output_dir or spec.output_dir or "sweep_output")
    cache_root = Path(cache_dir) if cache_dir is not None else out
    preflight(spec, out, cache_root, max_points=max_points, report=report,
              output_flag="-o" if output_dir is not None else "[output] dir")
    if scheduler:   # before any folder is made: a wrong address is told at once
        check_scheduler(scheduler, scheduler_timeout_s)
    out.mkdir(parents=True, exist_ok=True)
    points, tasks, run_results, task_results, counts, failed = execute(
        spec, cache_root, scheduler=scheduler, workers=workers, progress=progress, backend=backend,
        scheduler_timeout_s=scheduler_timeout_s, retry_failed=retry_failed)
    from cemg.study.table_units import signal_units_of, write_parquet

    features = collect_features(tasks, task_results)
    label_units = {a: u for p in points for a, u in p.label_units.items()}
    signal_units = signal_units_of(r["path"] for r in run_results[:1])

    def write_table(path, table):
        write_atomic(path, lambda p: write_parquet(p, table, units=label_units, signal_units=signal_units))

    if spec.chain:
        write_table(out / "features.parquet", features)
    methods = collect_features(tasks, task_results, "methods")
    artefacts = {"runs": [Path(r["path"]) for r in run_results]}
    for t, r in zip(tasks, task_results):
        artefacts.setdefault(t.kind, []).append(Path(r["path"]))
    res = SweepResult(out, features, {p.index: Path(r["path"]) for p, r in zip(points, run_results)}, points,
                      counts, artefacts, {"features": out / "features.parquet"} if spec.chain else {}, methods,
                      failed)
    if spec.methods:
        write_table(out / "methods.parquet", methods)
        res.written["methods"] = out / "methods.parquet"
    if spec.dataset is not None:
        from cemg.study.dataset import write_dataset

        paths = [r["path"] for t, r in zip(tasks, task_results) if t.kind == "windows"]
        res.written["dataset"] = write_dataset(out / "dataset.parquet", paths, spec.dataset, units=label_units,
                                               signal_units=signal_units, channels=spec.channels)
    if report:
        from cemg.study.sweep_report import write_sweep_report

        res.written.update(write_sweep_report(spec, res))
        if failed:
            _append_failed_section(res.written["report"], failed, len(points) + len(failed), cache_root)
    return res


def failed_points_lines(failed: list, n_points: int, cache_root: Path) -> list[str]:
    """The report's section on the bad points (Markdown lines), one line each."""
    return ["## Failed points", "",
            f"{len(failed)} of {n_points} grid points failed in their simulation; their analyses were not run, "
            "and every table and figure of this report leaves them out. Their records, with the rows each "
            f"logged before it failed (results files of status `failed`), are in `{Path(cache_root) / 'failed'}`; "
            "a rerun does not run them again unless asked (`cemg sweep SPEC --retry-failed`).", "",
            *[f"- {f.line()}" for f in failed], ""]


def _append_failed_section(report: Path, failed: list, n_points: int, cache_root: Path) -> None:
    text = Path(report).read_text().rstrip("\n") + "\n\n" + "\n".join(failed_points_lines(failed, n_points, cache_root))
    write_atomic(Path(report), lambda p: p.write_text(text))


def main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="cemg sweep", description="Run a sweep spec on Dask (see docs/sweeps.md).")
    p.add_argument("spec", help="a sweep spec .toml file, or the name of a shipped sweep (e.g. reference)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, tcp://host:port "
                                                     "(default: an embedded LocalCluster)")
    p.add_argument("--workers", type=int, default=None, help="worker processes of the embedded cluster "
                                                             "(default: min(2, cores))")
    p.add_argument("-o", "--output-dir", default=None, help="output folder (default: the spec's [output] dir, "
                                                            "else sweep_output)")
    p.add_argument("--cache", default=None, help="cache folder shared by the workers (default: the output folder)")
    p.add_argument("--max-points", type=int, default=None, metavar="N",
                   help=f"run a grid of up to N points and {ANALYSES_PER_POINT} N analyses (default {MAX_POINTS:,}; "
                        "a larger grid is refused before planning)")
    p.add_argument("--scheduler-timeout", type=float, default=SCHEDULER_TIMEOUT_S, metavar="S",
                   help=f"seconds the --scheduler may take to answer as a Dask scheduler (default {SCHEDULER_TIMEOUT_S:g})")
    p.add_argument("--retry-failed", action="store_true",
                   help="run again the points a previous sweep recorded as failed (default: report them, not rerun)")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    if a.workers is not None and a.workers < 1:
        p.error(f"--workers = {a.workers} must be >= 1")
    if a.max_points is not None and a.max_points < 1:
        p.error(f"--max-points = {a.max_points} must be >= 1")
    if not 0 < a.scheduler_timeout < math.inf:
        p.error(f"--scheduler-timeout = {a.scheduler_timeout} must be a positive number of seconds")
    if a.scheduler and a.workers is not None:
        p.error("--workers sets the embedded cluster; with --scheduler the cluster's own workers run the tasks")

    try:
        res = run_sweep(a.spec, output_dir=a.output_dir, cache_dir=a.cache, scheduler=a.scheduler,
                        workers=a.workers, progress=not a.no_progress, max_points=a.max_points,
                        scheduler_timeout_s=a.scheduler_timeout, retry_failed=a.retry_failed)
    except (CemgError, ValueError) as exc:   # ValueError: an analysis function's own argument check
        print(f"error: {exc}", file=sys.stderr)
        return 2
    counts = ", ".join(f"{k}: {v['computed']} computed, {v['reused']} reused" for k, v in res.counts.items())
    print(f"sweep written to {res.output_dir} ({counts}); report {res.written.get('report')}; "
          + dataset_summary(res))
    for f in res.failed:
        print(f"failed point {f.line()}", file=sys.stderr)
    if res.failed:
        print(f"{len(res.failed)} of {len(res.points) + len(res.failed)} grid points failed (left out; "
              "--retry-failed runs them again)", file=sys.stderr)
    return 1 if res.failed else 0


if __name__ == "__main__":
    sys.exit(main())
