"""Time-varying inputs of a scenario: a table (CSV or Parquet) of values against time, interpolated at the
communication points and set just before each ``fmi2DoStep``.

    [inputs]
    file = "load_profile.csv"      # relative to the scenario file; .csv or .parquet
    interpolation = "linear"       # or "hold"

The table has a column ``time`` (s, non-decreasing) and one column per input, named ``alias.variable``
(a Real input of that FMU, neither connected nor given a constant in ``[fmus.<alias>.inputs]``). The value
set before the step from t_n is the table's value at t_n, as fmpy's ``Input.apply(t_n, after_event=True)``
gives it for a co-simulation FMU (the class ``fmpy.simulation.Input`` of fmpy 0.3; docs/inputs.md):

- before the first time and after the last the first and last rows are held;
- ``linear``: ``w0 = (t1 - t)/(t1 - t0)``, ``w1 = 1 - w0``, ``v = w0 v0 + w1 v1`` between the rows
  around t (fmpy's arithmetic, in its order, so the values agree with fmpy's to the bit);
- ``hold``: the value of the last row at or before t (zero-order hold, fmpy's ``discrete``);
- a time given twice is a jump: at that time (within fmpy's ``math.isclose`` relative 1e-9) the value
  after the jump (the later row) applies, so a voltage sag written as two rows at 0.5 s acts from the
  step that starts at 0.5 s.

The values at t0 are also set in initialisation mode, as fmpy does, so the FMUs start on them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cemg.cosim.scenario import Scenario

REL_TOL = 1e-9  # math.isclose's default relative tolerance, which fmpy uses to find a time event


def _isclose(a, b):
    """``math.isclose(a, b)`` (relative tolerance 1e-9, no absolute tolerance) elementwise on finite values."""
    return np.abs(a - b) <= REL_TOL * np.maximum(np.abs(a), np.abs(b))


class InputProfile:
    """Values of some FMU inputs against time; ``names`` in the order of the value columns."""

    def __init__(self, time_s: np.ndarray, values: np.ndarray, names: list, interpolation: str, source: str):
        self.time_s = np.ascontiguousarray(time_s, dtype=np.float64)   # (m,) s
        self.values = np.ascontiguousarray(values, dtype=np.float64)   # (m, k) in each input's unit
        self.names, self.interpolation, self.source = list(names), interpolation, source

    def at(self, times_s: np.ndarray) -> np.ndarray:
        """The inputs' values at ``times_s`` (s): an (len(times_s), k) C-contiguous array (module docstring)."""
        t, v = self.time_s, self.values
        m = len(t)
        times_s = np.asarray(times_s, dtype=np.float64)
        if m < 2:
            return np.repeat(v[:1], len(times_s), axis=0)
        out = np.empty((len(times_s), v.shape[1]))
        i0 = np.searchsorted(t, times_s, side="left")  # first row at or after t
        out[i0 == 0] = v[0]
        out[i0 == m] = v[-1]
        inside = (i0 > 0) & (i0 < m)
        ti, ii = times_s[inside], i0[inside]
        if self.interpolation == "hold":
            # the row before t, then on over the rows at t (fmpy's discrete after_event loop)
            out[inside] = v[_advance(ii - 1, lambda j, nxt: (t[nxt] < ti) | _isclose(ti, t[nxt]), m)]
            return out
        event = _isclose(ti, t[ii]) & (ii < m - 1) & _isclose(t[ii], t[np.minimum(ii + 1, m - 1)])
        after = _advance(ii, lambda j, nxt: event & _isclose(t[j], t[nxt]), m)  # the last row of the jump
        t0, t1 = t[ii - 1], t[ii]
        w0 = (t1 - ti) / (t1 - t0)
        w1 = 1 - w0
        value = w0[:, None] * v[ii - 1] + w1[:, None] * v[ii]
        value[event] = v[after[event]]
        out[inside] = value
        return out

    def block(self, t0: float, h: float, n_from: int, n_to: int) -> np.ndarray:
        """Values at the communication points t0 + n*h, n in [n_from, n_to) (the master's t_n, bit for bit)."""
        return self.at(t0 + np.arange(n_from, n_to, dtype=np.int64) * h)


def _advance(j: np.ndarray, go, m: int) -> np.ndarray:
    """Move each row index on by one while a next row exists and ``go(j, next)`` holds (a vectorised while)."""
    while True:
        nxt = np.minimum(j + 1, m - 1)
        step = (j < m - 1) & go(j, nxt)
        if not step.any():
            return j
        j = j + step


def load_profile(sc: Scenario, descriptions: dict) -> InputProfile | None:
    """Read and check the scenario's ``[inputs]`` table against the FMUs' model descriptions; None without one."""
    if sc.input_file is None:
        return None
    path = sc.input_file
    if not path.is_file():
        raise sc.err("inputs.file", f"= {str(path)!r}: no such file")
    table = _read_table(sc, path)
    name = path.name
    if list(table)[:1] != ["time"]:
        raise sc.err("inputs.file", f"{name}: the first column must be 'time' (s), got {list(table)[:1]}")
    if len(table) < 2:
        raise sc.err("inputs.file", f"{name}: no input column besides 'time'; name each \"alias.variable\"")
    time_s = _numeric(sc, name, "time", table["time"])
    if len(time_s) == 0:
        raise sc.err("inputs.file", f"{name}: the table has no rows")
    bad = np.flatnonzero(np.diff(time_s) < 0)
    if bad.size:
        raise sc.err("inputs.file", f"{name}: column 'time' decreases at row {bad[0] + 2} "
                                    f"({time_s[bad[0]]!r} -> {time_s[bad[0] + 1]!r} s); it must be non-decreasing")
    vars_of = {a: {v.name: v for v in md.modelVariables} for a, md in descriptions.items()}
    connected = dict(sc.connections)
    given = [q for q in table if q != "time"]
    order = {a: i for i, a in enumerate(sc.order)}
    for q in given:
        alias, dot, var = q.partition(".")
        if not dot or alias not in sc.fmus:
            raise sc.err("inputs.file", f"{name}: column {q!r} must be \"alias.variable\" of an FMU "
                                        f"(aliases: {list(sc.fmus)})")
        v = vars_of[alias].get(var)
        if v is None or v.causality != "input":
            inputs = sorted(n for n, x in vars_of[alias].items() if x.causality == "input")
            raise sc.err("inputs.file", f"{name}: column {q!r}: {sc.fmus[alias].fmu!r} has no input {var!r}; "
                                        f"its inputs: {inputs}")
        if v.type != "Real":
            raise sc.err("inputs.file", f"{name}: column {q!r} is a {v.type} input; only Real inputs take a profile")
        if q in connected:
            raise sc.err("inputs.file", f"{name}: column {q!r} is an input connected to {connected[q]} in "
                                        "[connections]; an input takes either a connection or a profile")
        if var in sc.fmus[alias].inputs:
            raise sc.err("inputs.file", f"{name}: column {q!r} is also given a constant in [fmus.{alias}.inputs]")
        values = _numeric(sc, name, q, table[q])
        lo = float(v.min) if v.min is not None else -np.inf
        hi = float(v.max) if v.max is not None else np.inf
        out = np.flatnonzero((values < lo) | (values > hi))
        if out.size:
            raise sc.err("inputs.file", f"{name}: column {q!r} row {out[0] + 1} = {float(values[out[0]])!r} {v.unit or ''} "
                                        f"is out of the declared range [{lo:g}, {hi:g}]")
    names = sorted(given, key=lambda q: order[q.split(".")[0]])  # grouped by FMU, in stepping order
    values = np.column_stack([_numeric(sc, name, q, table[q]) for q in names])
    return InputProfile(time_s, values, names, sc.input_interpolation, str(path))


def _read_table(sc: Scenario, path: Path) -> dict:
    import pandas as pd

    readers = {".csv": lambda p: pd.read_csv(p, skipinitialspace=True), ".parquet": pd.read_parquet}
    reader = readers.get(path.suffix.lower())
    if reader is None:
        raise sc.err("inputs.file", f"= {path.name!r}: unknown table format {path.suffix!r}; allowed: .csv, .parquet")
    try:
        df = reader(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise sc.err("inputs.file", f"{path.name}: not a readable table ({exc})") from None
    columns = list(df.columns)
    if reader is readers[".csv"]:  # pandas renames a repeated CSV header (x, x.1): check the header itself
        import csv

        with open(path, newline="") as f:
            columns = [c.strip() for c in next(csv.reader(f), [])]
    twice = sorted({c for c in columns if columns.count(c) > 1})
    if twice:
        raise sc.err("inputs.file", f"{path.name}: column(s) {twice} appear twice; give each input once")
    return {str(c): df[c] for c in df.columns}


def _numeric(sc: Scenario, name: str, column: str, series) -> np.ndarray:
    import pandas as pd

    values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise sc.err("inputs.file", f"{name}: column {column!r} row {bad[0] + 1} = {series.iloc[bad[0]]!r} "
                                    "is not a finite number")
    return values
