"""Scenario files (TOML): what to simulate, with which FMUs, parameters, connections and logging.

A scenario names FMUs by an alias, sets their parameters (and constant inputs), connects outputs to
inputs, fixes the communication step and the windows, and lists the variables to log::

    [simulation]
    step_s = 1e-5            # communication step h; communication points t0 + n*h
    start_time_s = 0.0
    settle_time_s = 1.5      # simulated first, not logged (a whole number of steps)
    duration_s = 4.0         # logged window (a whole number of steps)
    algorithm = "gauss-seidel"          # or "jacobi"
    order = ["mechanical", "electrical"]  # Gauss-Seidel order (default: as the [fmus] are listed)
    seed = 0                 # recorded in the results for the downstream noise
    output = "results/healthy_25lb.parquet"   # relative to the scenario file

    [fmus.electrical]
    fmu = "InductionMotor"   # a project FMU (built on demand by cemg.fmus) or a path to a .fmu file
    parameters = { V_ll = 400.0, f_s = 50.0 }
    inputs = { }             # constant values of unconnected inputs (e.g. a prescribed speed)

    [connections]            # target = source
    "mechanical.T_e" = "electrical.T_e"
    "electrical.w_m" = "mechanical.w_m"

    [log]
    variables = ["mechanical.y_p", "electrical.i_as"]

    [labels]                 # free key = value pairs copied into the results metadata ("labels")
    crack_percent = 0.0      # (a study's Case writes its labels here; the master only carries them)

Every problem is reported by ``ScenarioError`` with the file, the key and what is allowed; the checks
that need the FMUs' model descriptions are in ``validate``.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

ALGORITHMS = ("gauss-seidel", "jacobi")
SIMULATION_KEYS = {"step_s", "start_time_s", "settle_time_s", "duration_s", "algorithm", "order", "seed", "output",
                   "description"}
FMU_KEYS = {"fmu", "parameters", "inputs"}
TOP_KEYS = {"simulation", "fmus", "connections", "log", "labels", "study"}


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the file, the key and what is allowed."""


@dataclass
class FMUSpec:
    alias: str
    fmu: str                      # project FMU name or path to a .fmu file
    parameters: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)


@dataclass
class Scenario:
    source: str                   # file name (or "<string>") used in messages
    text: str                     # the scenario text, recorded in the results metadata
    base_dir: Path
    fmus: dict                    # alias -> FMUSpec, in file order
    connections: list             # [(target "alias.var", source "alias.var")]
    log: list                     # ["alias.var"]
    step_s: float = 1e-5
    start_time_s: float = 0.0
    settle_time_s: float = 0.0
    duration_s: float = 4.0
    algorithm: str = "gauss-seidel"
    order: list = field(default_factory=list)
    seed: int = 0
    output: Path | None = None
    labels: dict = field(default_factory=dict)  # [labels]: carried into the results metadata unchanged
    extra: dict = field(default_factory=dict)   # sections other stages read (e.g. [study])

    @property
    def n_settle(self) -> int:
        return self._steps("settle_time_s")

    @property
    def n_log(self) -> int:
        return self._steps("duration_s")

    def _steps(self, name: str) -> int:
        n = whole_steps(getattr(self, name), self.step_s)
        if n is None:  # (parse_scenario checks it; this is for a Scenario changed after parsing)
            raise self.err(f"simulation.{name}", f"= {getattr(self, name)!r} s is not a whole number of steps of "
                                                 f"step_s = {self.step_s!r} s")
        return n

    def err(self, key: str, what: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: [{key}] {what}")


def load_scenario(path: str | Path) -> Scenario:
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: scenario file does not exist")
    return parse_scenario(path.read_text(), source=str(path), base_dir=path.parent)


def parse_scenario(text: str, source: str = "<string>", base_dir: str | Path = ".") -> Scenario:
    """Parse and check the structure of a scenario (no FMU needed)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    unknown = set(doc) - TOP_KEYS
    if unknown:
        raise ScenarioError(f"{source}: unknown section(s) {sorted(unknown)}; allowed: {sorted(TOP_KEYS)}")
    sim = doc.get("simulation", {})
    _require_table(source, "simulation", sim)
    unknown = set(sim) - SIMULATION_KEYS
    if unknown:
        raise ScenarioError(f"{source}: [simulation] unknown key(s) {sorted(unknown)}; allowed: {sorted(SIMULATION_KEYS)}")

    fmus_doc = doc.get("fmus")
    if not isinstance(fmus_doc, dict) or not fmus_doc:
        raise ScenarioError(f"{source}: [fmus] is missing or empty; give at least one [fmus.<alias>] table with fmu = ...")
    fmus = {}
    for alias, spec in fmus_doc.items():
        key = f"fmus.{alias}"
        _require_table(source, key, spec)
        if not alias.isidentifier():
            raise ScenarioError(f"{source}: [{key}] alias must be an identifier (letters, digits, _)")
        unknown = set(spec) - FMU_KEYS
        if unknown:
            raise ScenarioError(f"{source}: [{key}] unknown key(s) {sorted(unknown)}; allowed: {sorted(FMU_KEYS)}")
        if not isinstance(spec.get("fmu"), str):
            raise ScenarioError(f"{source}: [{key}] fmu must be a string: a project FMU name or a path to a .fmu file")
        for sub in ("parameters", "inputs"):
            _require_table(source, f"{key}.{sub}", spec.get(sub, {}))
        fmus[alias] = FMUSpec(alias, spec["fmu"], dict(spec.get("parameters", {})), dict(spec.get("inputs", {})))

    conns_doc = doc.get("connections", {})
    _require_table(source, "connections", conns_doc)
    connections = []
    for target, src in conns_doc.items():
        if not isinstance(src, str):
            raise ScenarioError(f"{source}: [connections] \"{target}\" must map to a string \"alias.variable\"")
        connections.append((_qualified(source, "connections", target, fmus), _qualified(source, "connections", src, fmus)))

    log_doc = doc.get("log", {})
    _require_table(source, "log", log_doc)
    variables = log_doc.get("variables", [])
    if set(log_doc) - {"variables"}:
        raise ScenarioError(f"{source}: [log] unknown key(s) {sorted(set(log_doc) - {'variables'})}; allowed: ['variables']")
    if not isinstance(variables, list) or not all(isinstance(v, str) for v in variables):
        raise ScenarioError(f"{source}: [log] variables must be a list of \"alias.variable\" strings")
    log = [_qualified(source, "log", v, fmus) for v in variables]
    if len(set(log)) != len(log):
        raise ScenarioError(f"{source}: [log] variables lists a variable twice")

    sc = Scenario(source=source, text=text, base_dir=Path(base_dir), fmus=fmus, connections=connections, log=log,
                  extra={k: v for k, v in doc.items() if k == "study"})
    labels = doc.get("labels", {})
    _require_table(source, "labels", labels)
    bad = sorted(k for k, v in labels.items() if isinstance(v, (dict, list)))
    if bad:
        raise sc.err("labels", f"{bad}: a label must be a number, a string or a boolean")
    sc.labels = dict(labels)
    for name in ("step_s", "start_time_s", "settle_time_s", "duration_s"):
        if name in sim:
            value = sim[name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise sc.err(f"simulation.{name}", f"must be a finite number of seconds, got {value!r}")
            setattr(sc, name, float(value))
    if not sc.step_s > 0:
        raise sc.err("simulation.step_s", f"must be > 0 s, got {sc.step_s!r}")
    for name in ("settle_time_s", "duration_s"):
        value = getattr(sc, name)
        if value < 0 or (name == "duration_s" and value == 0):
            raise sc.err(f"simulation.{name}", f"must be {'> 0' if name == 'duration_s' else '>= 0'} s, got {value!r}")
        if whole_steps(value, sc.step_s) is None:
            raise sc.err(f"simulation.{name}", f"= {value!r} s is not a whole number of steps of step_s = "
                                               f"{sc.step_s!r} s (to {STEP_COUNT_TOLERANCE:g} steps)")
    algorithm = sim.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        raise sc.err("simulation.algorithm", f"= {algorithm!r}; allowed: {list(ALGORITHMS)}")
    sc.algorithm = algorithm
    order = sim.get("order", list(fmus))
    if not isinstance(order, list) or sorted(order) != sorted(fmus):
        raise sc.err("simulation.order", f"= {order!r} must list every FMU alias once: {list(fmus)}")
    sc.order = list(order)
    seed = sim.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise sc.err("simulation.seed", f"must be an integer >= 0, got {seed!r}")
    sc.seed = seed
    if "output" in sim:
        if not isinstance(sim["output"], str):
            raise sc.err("simulation.output", "must be a path string")
        sc.output = (sc.base_dir / sim["output"]) if not Path(sim["output"]).is_absolute() else Path(sim["output"])
    if not log:
        raise sc.err("log", "variables is empty: name at least one \"alias.variable\" to log")
    return sc


def validate(sc: Scenario, descriptions: dict) -> None:
    """Check a parsed scenario against the FMUs' model descriptions (alias -> fmpy ModelDescription)."""
    vars_of = {a: {v.name: v for v in md.modelVariables} for a, md in descriptions.items()}

    def var(key: str, qualified: str):
        alias, name = qualified.split(".", 1)
        v = vars_of[alias].get(name)
        if v is None:
            known = sorted(n for n, x in vars_of[alias].items() if x.causality in ("input", "output", "parameter"))
            raise sc.err(key, f"{qualified}: FMU {sc.fmus[alias].fmu!r} has no variable {name!r}; its variables: {known}")
        return v

    for alias, spec in sc.fmus.items():
        for sub, causality in (("parameters", "parameter"), ("inputs", "input")):
            for name, value in spec.__dict__[sub].items():
                key = f"fmus.{alias}.{sub}"
                v = var(key, f"{alias}.{name}")
                if v.causality != causality:
                    raise sc.err(key, f"{name} is a{'n' if v.causality[0] in 'aeiou' else ''} {v.causality} of "
                                      f"{spec.fmu!r}, not a{'n' if causality == 'input' else ''} {causality}")
                check_value(sc, key, name, v, value)
    targets = set()
    for target, source in sc.connections:
        t, s = var("connections", target), var("connections", source)
        if t.causality != "input":
            raise sc.err("connections", f"target {target} is a{'n' if t.causality[0] in 'aeiou' else ''} "
                                        f"{t.causality}; a connection must end at an input")
        if s.causality != "output":
            raise sc.err("connections", f"source {source} is a{'n' if s.causality[0] in 'aeiou' else ''} "
                                        f"{s.causality}; a connection must start at an output")
        if target.split(".")[0] == source.split(".")[0]:
            raise sc.err("connections", f"{source} -> {target} connects an FMU to itself (algebraic loop)")
        if target in targets:
            raise sc.err("connections", f"input {target} is connected twice; an input takes one source")
        targets.add(target)
        if t.type != s.type:
            raise sc.err("connections", f"{source} ({s.type}) -> {target} ({t.type}): types differ")
        if t.type != "Real":
            raise sc.err("connections", f"{source} -> {target}: only Real connections are supported, got {t.type}")
        if (t.unit or "") != (s.unit or ""):
            raise sc.err("connections", f"{source} [{s.unit or '1'}] -> {target} [{t.unit or '1'}]: units differ")
        alias, name = target.split(".", 1)
        if name in sc.fmus[alias].inputs:
            raise sc.err("connections", f"{target} is connected and also given a constant in [fmus.{alias}.inputs]")
    for q in sc.log:
        v = var("log", q)
        if v.type != "Real":
            raise sc.err("log", f"{q} is {v.type}; only Real variables can be logged")


STEP_COUNT_TOLERANCE = 1e-9  # steps, absolute


def whole_steps(time_s: float, step_s: float) -> int | None:
    """``time_s / step_s`` as an integer when it is one to ``STEP_COUNT_TOLERANCE`` steps, else None.

    The quotient is taken of the decimal numbers the scenario wrote (the shortest repr of each double,
    which reads back as the same double), exactly: ``4.0 / 1e-5`` is then exactly 400000 steps, while the
    binary quotient is 399999.99999999994 and the exact quotient of the two doubles is off by 1.6e-9 steps
    at 2e7 steps (1e-5 is not a binary fraction), so an absolute tolerance would reject good scenarios.
    """
    from decimal import Decimal, localcontext

    with localcontext() as ctx:
        ctx.prec = 60
        n = Decimal(repr(float(time_s))) / Decimal(repr(float(step_s)))
        k = n.to_integral_value()
        return int(k) if abs(n - k) <= Decimal(repr(STEP_COUNT_TOLERANCE)) else None


def resolve_file_parameters(sc: Scenario, descriptions: dict) -> None:
    """Relative file paths in String parameters and inputs are resolved from the scenario's folder, as the
    ``fmu`` paths are (otherwise an FMU opens them from the working directory of whoever runs it).

    FMI 2.0 has no file type, so this is the convention of the project's FMUs: a String value is a list of
    candidates separated by ``;``; each relative candidate that names something in the scenario's folder
    becomes its absolute path (others stay, e.g. a file name the FMU looks up in its own ``resources/``).
    A candidate that exists but is not a regular file (a folder, a FIFO, a device) is an error: an FMU
    opening a FIFO would wait for a writer forever."""
    for alias, spec in sc.fmus.items():
        md = descriptions[alias]
        strings = {v.name for v in md.modelVariables if v.type == "String"}
        for sub in ("parameters", "inputs"):
            values = getattr(spec, sub)
            for name in [n for n in values if n in strings and isinstance(values[n], str)]:
                out = []
                for cand in values[name].split(";"):
                    c = cand.strip()
                    path = Path(c) if Path(c).is_absolute() else sc.base_dir / c
                    if c and os.path.lexists(path):
                        if not path.is_file():
                            raise sc.err(f"fmus.{alias}.{sub}", f"{name} = {values[name]!r}: {path} is not a "
                                                                f"regular file")
                        c = str(path.resolve())
                    out.append(c)
                values[name] = ";".join(out)


def check_value(sc: Scenario, key: str, name: str, v, value) -> None:
    """Type and declared range of a parameter or input value against the model description."""
    expected = {"Real": (int, float), "Integer": (int,), "Boolean": (bool,), "String": (str,)}[v.type]
    if (isinstance(value, bool) and v.type != "Boolean") or not isinstance(value, expected):
        raise sc.err(key, f"{name} = {value!r}: {v.type} expected")
    if v.type in ("Real", "Integer"):
        if not math.isfinite(value):
            raise sc.err(key, f"{name} = {value!r} is not finite")
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        if not lo <= value <= hi:
            raise sc.err(key, f"{name} = {value!r} {v.unit or ''} is out of the declared range [{lo:g}, {hi:g}]")


def _require_table(source: str, key: str, value) -> None:
    if not isinstance(value, dict):
        raise ScenarioError(f"{source}: [{key}] must be a table, got {type(value).__name__}")


def _qualified(source: str, key: str, name: str, fmus: dict) -> str:
    alias, dot, var = name.partition(".")
    if not dot or not var:
        raise ScenarioError(f"{source}: [{key}] {name!r} must be \"alias.variable\" (aliases: {list(fmus)})")
    if alias not in fmus:
        raise ScenarioError(f"{source}: [{key}] {name!r}: no FMU with alias {alias!r}; aliases: {list(fmus)}")
    return name
