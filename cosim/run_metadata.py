"""The metadata of a run's results (key ``cemg`` of the results file, ``docs/results-files.md``): what the run
was (the scenario, the FMUs' SHA-256, every parameter value used, the package versions) and how it ended.
"""
from __future__ import annotations

import hashlib
import platform
from datetime import datetime, timezone
from pathlib import Path

from cemg.cosim import vartypes
from cemg.cosim.inputs import InputProfile
from cemg.cosim.scenario import Scenario
from cemg.cosim.units import unit_of
from cemg.cosim.varref import VarRef


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def describe(descriptions: dict, column: VarRef) -> dict:
    """A column's unit, description and results dtype (:mod:`cemg.cosim.vartypes`)."""
    md = descriptions[column.alias]
    v = next(v for v in md.modelVariables if v.name == column.name)
    vt = vartypes.var_type(v, md.fmiVersion.startswith("3."))
    return {"unit": unit_of(v) or "", "description": v.description or "", "dtype": vt.column}


def parameter_values(md, given: dict) -> dict:
    """Every parameter of an FMU with the value the run used: the scenario's, else the declared start."""
    def cast(v):
        vt = vartypes.var_type(v, md.fmiVersion.startswith("3."))
        if vt is None or v.type == "Enumeration":
            return float if v.type == "Float32" else str
        return {"real": float, "boolean": lambda s: str(s).lower() in ("true", "1")}.get(vt.kind, int)
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.start is not None:
            try:
                out[v.name] = cast(v)(v.start)
            except ValueError:
                out[v.name] = v.start
    out.update(given)
    return out


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("cemg", "fmpy", "numpy", "pandas", "pyarrow"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def run_metadata(sc: Scenario, paths: dict, descriptions: dict, conversions: dict, profile: InputProfile | None,
                 warnings: list, loop: str) -> dict:
    """The metadata known before the first step (the columns, the status and the end are added later)."""
    h, t0 = sc.step_s, sc.start_time_s
    return {
        "format": "cemg-results-1", "scenario_file": sc.source, "scenario": sc.text, "seed": sc.seed,
        "step_s": h, "start_time_s": t0, "settle_time_s": sc.settle_time_s, "duration_s": sc.duration_s,
        "log_start_time_s": t0 + sc.n_settle * h, "algorithm": sc.algorithm, "order": sc.order,
        "coupling": sc.coupling,
        "extrapolation_order": sc.extrapolation_order if sc.coupling == "extrapolate" else 0,  # zoh holds: order 0
        "connections": [f"{s} -> {t}" for t, s in sc.connections],
        "connection_units": {t: {"source": s, "source_unit": conversions[t].source_unit,
                                 "target_unit": conversions[t].target_unit, "factor": conversions[t].factor,
                                 "offset": conversions[t].offset} for t, s in sc.connections},
        "warnings": warnings,
        "fmus": {a: {"fmu": sc.fmus[a].fmu, "file": paths[a].name, "sha256": sha256(paths[a]),
                     "model_name": descriptions[a].modelName, "guid": descriptions[a].guid,
                     "fmi_version": descriptions[a].fmiVersion,
                     "parameters": sc.fmus[a].parameters, "inputs": sc.fmus[a].inputs, "start": sc.fmus[a].start,
                     "parameter_values": parameter_values(descriptions[a], sc.fmus[a].parameters)} for a in sc.fmus},
        "inputs": None if profile is None else {"file": sc.input_file.name, "sha256": sha256(sc.input_file),
                                                "interpolation": profile.interpolation, "columns": profile.names},
        "loop": loop,
        "labels": sc.labels,
        "versions": versions(),
    }


def record_end(meta: dict, failure: str | None, rows: int, sc: Scenario, ended: str | None = None) -> None:
    """How the run ended: ``status`` (complete, failed, interrupted, or terminated: an FMU asked to end the
    simulation early, ``ended`` its one-line notice, kept as ``notice``), the error, the rows logged, the time
    of the last row (s) and when the results were made (UTC)."""
    t0, h = sc.start_time_s, sc.step_s
    meta["status"] = "terminated" if ended is not None else "complete" if failure is None else (
        "interrupted" if failure.startswith("stopped by") else "failed")
    meta["error"] = failure
    if ended is not None:
        meta["notice"] = ended
    meta["rows"] = int(rows)
    meta["stopped_at_s"] = float(t0 + (sc.n_settle + rows - 1) * h) if rows else None
    meta["created"] = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")
