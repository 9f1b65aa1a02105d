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
    loop = "compiled"        # the stepping loop: "compiled" (C, default) or "python" (the reference)
    coupling = "extrapolate" # exchanged Real values: "extrapolate" (default) or "zoh" (held; docs/coupling.md)
    extrapolation_order = 2  # with "extrapolate": 0, 1 or 2 (polynomial over the last points; default 2)
    max_wall_s = 3600.0      # optional: wall-clock limit of the whole run (s); exceeded: the run fails
    max_step_wall_s = 10.0   # optional: wall-clock limit of one communication step (s), honoured by a
                             # supervised run (run_scenario(isolate=True), cemg simulate): a hung FMU fails

    [fmus.electrical]
    fmu = "InductionMotor"   # a project FMU (built on demand by cemg.fmus) or a path to an FMI 2.0 or 3.0
                             # co-simulation .fmu file
    parameters = { V_ll = 400.0, f_s = 50.0 }
    inputs = { }             # constant values of unconnected inputs (e.g. a prescribed speed), or "start"
                             # to leave an input at its declared start value: inputs = { w_m = "start" }
    start = { }              # start values of other variables the FMU lets one set (FMI initial = "exact"
                             # or "approx", e.g. a state's start value)

    [connections]            # target = source
    "mechanical.T_e" = "electrical.T_e"
    "electrical.w_m" = "mechanical.w_m"
    # a table overrides the source's unit (for an FMU that declares a wrong one or none), or gives the map:
    # "mechanical.T_e" = { source = "motor.tau", unit = "N.m" }
    # "motor.omega" = { source = "mechanical.w_m", factor = 9.549296585513721, offset = 0.0 }

    [log]
    variables = ["mechanical.y_p", "electrical.i_as"]

    [inputs]                 # time-varying inputs (cemg.cosim.inputs): a table against time
    file = "load_profile.csv"  # .csv or .parquet, columns time and "alias.variable"; relative to the scenario
    interpolation = "linear" # or "hold"

    [channels]               # what logged variables measure, by role (each optional; read by the analysis)
    vibration = "mechanical.y_p"
    current = "electrical.i_as"
    angle = "mechanical.theta_p"     # the shaft angle the records are averaged over, rad
    speed = "mechanical.w_p"         # that shaft's speed, rad/s
    crack_level = "mechanical.crack_level"   # what the FMU reports as the simulated crack level, %

    [labels]                 # free key = value pairs copied into the results metadata ("labels")
    crack_percent = 0.0      # (a study's Case writes its labels here; the master only carries them)

Every input of every FMU is connected, given a value in ``inputs``, or explicitly left at its start value
(``"start"``; for a String input the word ``"start"`` also means this); an input left out is an error,
since a forgotten connection would otherwise run with the input frozen at its start value.

Types (``cemg.cosim.vartypes``): Real/Float64, the integer types, Boolean and Enumeration variables are
logged, connected and fed from a table; a connection joins two variables of one type (FMI 2.0 Integer is
FMI 3.0 Int32), with no implicit conversion; a mismatch is an error naming both sides.

Units (``cemg.cosim.units``): a connection between convertible units converts (rad/s -> rpm, N.mm -> N.m:
the affine map of the FMUs' ``<UnitDefinitions>``); a unitless variable connected to a unit-bearing one
passes its value unchanged with a warning; incompatible dimensions are an error naming both sides.

Every problem is reported by ``ScenarioError`` with the file, the key and what is allowed; the checks
that need the FMUs' model descriptions are in ``validate``.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from cemg.cosim import vartypes
from cemg.errors import CemgError

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

ALGORITHMS = ("gauss-seidel", "jacobi")
LOOPS = ("compiled", "python")
COUPLINGS = ("zoh", "extrapolate")
EXTRAPOLATION_ORDERS = (0, 1, 2)
INTERPOLATIONS = ("linear", "hold")
SIMULATION_KEYS = {"step_s", "start_time_s", "settle_time_s", "duration_s", "algorithm", "order", "seed", "output",
                   "description", "loop", "coupling", "extrapolation_order", "max_wall_s", "max_step_wall_s"}
INPUTS_KEYS = {"file", "interpolation"}
FMU_KEYS = {"fmu", "parameters", "inputs", "start"}
CONNECTION_KEYS = {"source", "unit", "factor", "offset"}
KEEP_START = "start"  # inputs = { x = "start" }: leave input x at its declared start value
REAL_TYPES = ("Real", "Float64")  # FMI 2.0 and FMI 3.0 names of the double type
VALUE_TYPES = {"Real": (int, float), "Float64": (int, float), "Float32": (int, float), "Boolean": (bool,),
               "String": (str,), **{t: (int,) for t in ("Integer", "Int8", "UInt8", "Int16", "UInt16", "Int32",
                                                        "UInt32", "Int64", "UInt64", "Enumeration")}}
INT_RANGES = {"Integer": (-2**31, 2**31 - 1), **{f"{u}Int{b}": ((0, 2**b - 1) if u else (-2**(b - 1), 2**(b - 1) - 1))
                                                 for u in ("", "U") for b in (8, 16, 32, 64)}}
TOP_KEYS = {"simulation", "fmus", "connections", "log", "labels", "study", "inputs", "channels"}


class ScenarioError(CemgError, ValueError):
    """A scenario that cannot be run; the message names the file, the key and what is allowed."""


@dataclass
class FMUSpec:
    alias: str
    fmu: str                      # project FMU name or path to a .fmu file
    parameters: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)   # name -> constant value, or KEEP_START
    start: dict = field(default_factory=dict)    # start values of other settable variables

    def start_values(self) -> dict:
        """Every value the master sets before the first step (inputs left at their start value excluded)."""
        return {**self.parameters, **{k: v for k, v in self.inputs.items() if v != KEEP_START}, **self.start}


@dataclass(frozen=True)
class Channels:
    """The ``[channels]`` table: which variable (``"alias.variable"``) plays which role, so that no stage
    guesses a role from an alias or a variable name. Every role is optional here (None: not declared); the
    master does not read them, the stages that analyse its results do."""
    vibration: str | None = None     # a vibration of the drive (displacement, velocity or acceleration)
    current: str | None = None       # a stator phase current, A
    angle: str | None = None         # the angle of the shaft the records are averaged over, rad
    speed: str | None = None         # that shaft's angular speed, rad/s
    crack_level: str | None = None   # the crack level the FMU simulates (reported by the FMU), %

    def declared(self) -> dict:
        """role -> variable of the roles the scenario declares."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


CHANNEL_ROLES = tuple(f.name for f in dataclasses.fields(Channels))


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
    description: str = ""          # [simulation] description: free text
    output: Path | None = None
    loop: str = "compiled"                      # the master's stepping loop (LOOPS)
    coupling: str = "extrapolate"               # how exchanged Real values are set (COUPLINGS, docs/coupling.md)
    extrapolation_order: int = 2                # polynomial order of "extrapolate" (EXTRAPOLATION_ORDERS);
                                                # not read with "zoh"
    max_wall_s: float | None = None             # wall-clock limit of the run (s); None: none
    max_step_wall_s: float | None = None        # wall-clock limit of one communication step (s); None: none
    input_file: Path | None = None              # [inputs] file: time-varying inputs (cemg.cosim.inputs)
    input_interpolation: str = "linear"         # [inputs] interpolation (INTERPOLATIONS)
    labels: dict = field(default_factory=dict)  # [labels]: carried into the results metadata unchanged
    extra: dict = field(default_factory=dict)   # sections other stages read (e.g. [study])
    # target -> {"unit": "N.m"} (what the source really delivers) or {"factor": F, "offset": O}
    connection_overrides: dict = field(default_factory=dict)
    channels: Channels = field(default_factory=Channels)   # [channels]: the roles of logged variables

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
    return scenario_from_doc(doc, text=text, source=source, base_dir=base_dir)


def scenario_from_doc(doc: dict, *, text: str, source: str = "<string>", base_dir: str | Path = ".") -> Scenario:
    """The :class:`Scenario` of a scenario document (the dict ``tomllib`` reads), checked as
    :func:`parse_scenario` checks a file; ``text`` is what the results metadata records (the document's TOML,
    written once by whoever built the document in memory). ``doc`` is copied, never changed."""
    doc = copy.deepcopy(doc)
    unknown = set(doc) - TOP_KEYS
    if unknown:
        raise ScenarioError(f"{source}: unknown section(s) {sorted(unknown)}; allowed: {sorted(TOP_KEYS)}")
    sim = doc.get("simulation", {})
    _require_table(source, "simulation", sim)
    unknown = set(sim) - SIMULATION_KEYS
    if unknown:
        raise ScenarioError(f"{source}: [simulation] unknown key(s) {sorted(unknown)}; allowed: {sorted(SIMULATION_KEYS)}")
    fmus = _fmus_of(source, doc.get("fmus"))
    connections, overrides = _connections_of(source, doc.get("connections", {}), fmus)
    log = _log_of(source, doc.get("log", {}), fmus)
    sc = Scenario(source=source, text=text, base_dir=Path(base_dir), fmus=fmus, connections=connections, log=log,
                  extra={k: v for k, v in doc.items() if k == "study"}, connection_overrides=overrides,
                  channels=parse_channels(source, doc.get("channels", {}), fmus))
    labels = doc.get("labels", {})
    _require_table(source, "labels", labels)
    bad = sorted(k for k, v in labels.items() if isinstance(v, (dict, list)))
    if bad:
        raise sc.err("labels", f"{bad}: a label must be a number, a string or a boolean")
    sc.labels = dict(labels)
    _simulation_into(sc, sim)
    _inputs_into(sc, doc.get("inputs"))
    if not log:
        raise sc.err("log", "variables is empty: name at least one \"alias.variable\" to log")
    return sc


def _fmus_of(source: str, fmus_doc) -> dict:
    """The ``[fmus.<alias>]`` tables as alias -> :class:`FMUSpec`, in file order."""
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
        for sub in ("parameters", "inputs", "start"):
            _require_table(source, f"{key}.{sub}", spec.get(sub, {}))
        fmus[alias] = FMUSpec(alias, spec["fmu"], dict(spec.get("parameters", {})), dict(spec.get("inputs", {})),
                              dict(spec.get("start", {})))
    return fmus


def _connections_of(source: str, conns_doc, fmus: dict) -> tuple[list, dict]:
    """``[connections]`` as [(target, source)] and the unit/factor overrides by target."""
    _require_table(source, "connections", conns_doc)
    connections, overrides = [], {}
    for target, src in conns_doc.items():
        if isinstance(src, dict):
            src, override = _connection_override(source, target, src)
            overrides[target] = override
        if not isinstance(src, str):
            raise ScenarioError(f"{source}: [connections] \"{target}\" must map to a string \"alias.variable\" "
                                f"or a table {{ source = \"alias.variable\", unit = ... | factor = ..., offset = ... }}")
        connections.append((_qualified(source, "connections", target, fmus), _qualified(source, "connections", src, fmus)))
    return connections, overrides


def _log_of(source: str, log_doc, fmus: dict) -> list:
    """``[log] variables`` as a list of qualified names (each once)."""
    _require_table(source, "log", log_doc)
    variables = log_doc.get("variables", [])
    if set(log_doc) - {"variables"}:
        raise ScenarioError(f"{source}: [log] unknown key(s) {sorted(set(log_doc) - {'variables'})}; allowed: ['variables']")
    if not isinstance(variables, list) or not all(isinstance(v, str) for v in variables):
        raise ScenarioError(f"{source}: [log] variables must be a list of \"alias.variable\" strings")
    log = [_qualified(source, "log", v, fmus) for v in variables]
    if len(set(log)) != len(log):
        raise ScenarioError(f"{source}: [log] variables lists a variable twice")
    return log


def parse_channels(source: str, channels_doc, fmus: dict) -> Channels:
    """``[channels]``: role = "alias.variable" for the roles of :class:`Channels` (each optional)."""
    _require_table(source, "channels", channels_doc)
    unknown = set(channels_doc) - set(CHANNEL_ROLES)
    if unknown:
        raise ScenarioError(f"{source}: [channels] unknown role(s) {sorted(unknown)}; allowed: {list(CHANNEL_ROLES)}")
    for role, name in channels_doc.items():
        if not isinstance(name, str):
            raise ScenarioError(f"{source}: [channels] {role} = {name!r} must be a string \"alias.variable\"")
        _qualified(source, "channels", name, fmus)
    return Channels(**channels_doc)


def _simulation_into(sc: Scenario, sim: dict) -> None:
    """The ``[simulation]`` values into ``sc``, checked (times in s, whole numbers of steps)."""
    for name in ("step_s", "start_time_s", "settle_time_s", "duration_s"):
        if name in sim:
            value = sim[name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise sc.err(f"simulation.{name}", f"must be a finite number of seconds, got {value!r}")
            setattr(sc, name, float(value))
    if not sc.step_s > 0:
        raise sc.err("simulation.step_s", f"must be > 0 s, got {sc.step_s!r}")
    for name in ("max_wall_s", "max_step_wall_s"):
        if name in sim:
            value = sim[name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
                raise sc.err(f"simulation.{name}", f"must be a finite number of seconds of wall time > 0, got {value!r}")
            setattr(sc, name, float(value))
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
    order = sim.get("order", list(sc.fmus))
    if not isinstance(order, list) or sorted(order) != sorted(sc.fmus):
        raise sc.err("simulation.order", f"= {order!r} must list every FMU alias once: {list(sc.fmus)}")
    sc.order = list(order)
    seed = sim.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise sc.err("simulation.seed", f"must be an integer >= 0, got {seed!r}")
    sc.seed = seed
    description = sim.get("description", "")
    if not isinstance(description, str):
        raise sc.err("simulation.description", "must be a string")
    sc.description = description
    loop = sim.get("loop", "compiled")
    if loop not in LOOPS:
        raise sc.err("simulation.loop", f"= {loop!r}; allowed: {list(LOOPS)}")
    sc.loop = loop
    _coupling(sc, sim)
    if "output" in sim:
        if not isinstance(sim["output"], str):
            raise sc.err("simulation.output", "must be a path string")
        sc.output = (sc.base_dir / sim["output"]) if not Path(sim["output"]).is_absolute() else Path(sim["output"])


def _inputs_into(sc: Scenario, inputs) -> None:
    """The ``[inputs]`` table (time-varying inputs from a file) into ``sc``, checked."""
    if inputs is None:
        return
    _require_table(sc.source, "inputs", inputs)
    unknown = set(inputs) - INPUTS_KEYS
    if unknown:
        raise sc.err("inputs", f"unknown key(s) {sorted(unknown)}; allowed: {sorted(INPUTS_KEYS)}")
    if not isinstance(inputs.get("file"), str) or not inputs["file"]:
        raise sc.err("inputs.file", "must be the path of a .csv or .parquet table (relative to the scenario)")
    sc.input_file = sc.base_dir / inputs["file"] if not Path(inputs["file"]).is_absolute() else Path(inputs["file"])
    sc.input_interpolation = inputs.get("interpolation", "linear")
    if sc.input_interpolation not in INTERPOLATIONS:
        raise sc.err("inputs.interpolation", f"= {sc.input_interpolation!r}; allowed: {list(INTERPOLATIONS)}")


def validate(sc: Scenario, descriptions: dict, profiled=()) -> dict:
    """Check a parsed scenario against the FMUs' model descriptions (alias -> fmpy ModelDescription, FMI 2.0
    or 3.0); returns target -> ``units.Conversion`` for every connection, in ``sc.connections`` order.
    ``profiled``: the qualified inputs the ``[inputs]`` table drives (they count as given)."""
    from fmpy.simulation import settable_in_initialization_mode, settable_in_instantiated

    vars_of = {a: {v.name: v for v in md.modelVariables} for a, md in descriptions.items()}

    def var(key: str, qualified: str):
        alias, name = qualified.split(".", 1)
        v = vars_of[alias].get(name)
        if v is None:
            known = sorted(n for n, x in vars_of[alias].items() if x.causality in ("input", "output", "parameter"))
            raise sc.err(key, f"{qualified}: FMU {sc.fmus[alias].fmu!r} has no variable {name!r}; its variables: {known}")
        if getattr(v, "dimensions", None):
            raise sc.err(key, f"{qualified} is an FMI 3.0 array; only scalar variables are supported")
        return v

    for alias, spec in sc.fmus.items():
        for sub, causality in (("parameters", "parameter"), ("inputs", "input")):
            for name, value in spec.__dict__[sub].items():
                key = f"fmus.{alias}.{sub}"
                v = var(key, f"{alias}.{name}")
                if v.causality != causality:
                    raise sc.err(key, f"{name} is a{'n' if v.causality[0] in 'aeiou' else ''} {v.causality} of "
                                      f"{spec.fmu!r}, not a{'n' if causality == 'input' else ''} {causality}")
                if not (sub == "inputs" and value == KEEP_START):
                    check_value(sc, key, name, v, value)
        for name, value in spec.start.items():
            key = f"fmus.{alias}.start"
            v = var(key, f"{alias}.{name}")
            if v.causality in ("parameter", "input"):
                raise sc.err(key, f"{name} is a{'n' if v.causality == 'input' else ''} {v.causality}: give it in "
                                  f"[fmus.{alias}.{v.causality}s]")
            check_value(sc, key, name, v, value)
        for name, value in spec.start_values().items():
            # FMI 2.0 4.2.4 / FMI 3.0 4.2.1: which variables may be set before and in initialization mode
            v = vars_of[alias][name]
            if not (settable_in_instantiated(v) or settable_in_initialization_mode(v)):
                raise sc.err(f"fmus.{alias}", f"{name} (causality {v.causality}, variability {v.variability}, "
                                              f"initial {v.initial}) cannot be set by the master; FMI allows "
                                              f"setting only non-constant variables with initial = exact or approx, "
                                              f"and inputs")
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
        s_vt, t_vt = stepped_type(descriptions, source), stepped_type(descriptions, target)
        if s_vt is None or t_vt is None:
            raise sc.err("connections", f"{source} ({s.type}) -> {target} ({t.type}): the master connects only "
                                        f"{', '.join(vartypes.STEPPED)} variables")
        if s_vt.kind != t_vt.kind:
            raise sc.err("connections", f"{source} ({s.type}) -> {target} ({t.type}): the types differ; a connection "
                                        f"joins variables of one type, with no implicit conversion (docs/interop.md)")
        if s_vt.kind != "real" and target in sc.connection_overrides:
            raise sc.err("connections", f"\"{target}\": unit, factor and offset apply to Real connections only; "
                                        f"{source} -> {target} is {s.type}")
        alias, name = target.split(".", 1)
        if name in sc.fmus[alias].inputs:
            raise sc.err("connections", f"{target} is connected and also given a constant in [fmus.{alias}.inputs]")
    for alias, md in descriptions.items():
        for v in md.modelVariables:
            if v.causality == "input" and f"{alias}.{v.name}" not in targets and v.name not in sc.fmus[alias].inputs \
                    and f"{alias}.{v.name}" not in profiled:
                raise sc.err(f"fmus.{alias}.inputs", f"input {alias}.{v.name} of FMU {sc.fmus[alias].fmu!r} is "
                                                     f"neither connected nor given a value: connect it in "
                                                     f"[connections], give it a value, or leave it at its start "
                                                     f"value ({v.start}) with inputs = {{ {v.name} = \"start\" }}")
    for q in sc.channels.declared().values():
        var("channels", q)
    for q in sc.log:
        v = var("log", q)
        if stepped_type(descriptions, q) is None:
            raise sc.err("log", f"{q} is {v.type}; the master logs only {', '.join(vartypes.STEPPED)} variables")
    from cemg.cosim import units

    return {target: (connection_conversion(sc, descriptions, target, source)
                     if stepped_type(descriptions, source).kind == "real" else units.Conversion())
            for target, source in sc.connections}


def stepped_type(descriptions: dict, qualified: str):
    """The :class:`cemg.cosim.vartypes.VarType` of ``alias.variable`` (None: a type the loops do not step)."""
    alias, name = qualified.split(".", 1)
    md = descriptions[alias]
    v = next(v for v in md.modelVariables if v.name == name)
    return vartypes.var_type(v, md.fmiVersion.startswith("3."))


def connection_conversion(sc: Scenario, descriptions: dict, target: str, source: str):
    """The affine map of one connection (``cemg.cosim.units``): the scenario's factor/offset if given; else
    from the source's unit (or the scenario's ``unit`` override of it) to the target's, by the FMUs'
    ``<UnitDefinitions>``; a unitless side passes the value unchanged with a warning."""
    from cemg.cosim import units

    (t_alias, t_name), (s_alias, s_name) = target.split(".", 1), source.split(".", 1)
    t = next(v for v in descriptions[t_alias].modelVariables if v.name == t_name)
    s = next(v for v in descriptions[s_alias].modelVariables if v.name == s_name)
    t_unit, s_unit = units.unit_of(t), units.unit_of(s)
    override = sc.connection_overrides.get(target, {})
    if "factor" in override:
        return units.Conversion(override["factor"], override["offset"], s_unit or "", t_unit or "",
                                f"{source} -> {target}: factor {override['factor']!r} and offset "
                                f"{override['offset']!r} from the scenario replace any unit conversion")
    tables = {a: units.unit_table(md) for a, md in descriptions.items()}
    if "unit" in override:
        s_unit = override["unit"]
        found = [tables[a][s_unit] for a in [s_alias, t_alias, *tables] if s_unit in tables[a]]
        if not found:
            known = sorted({n for tab in tables.values() for n in tab})
            raise sc.err("connections", f"\"{target}\": unit = {s_unit!r} is defined by none of the FMUs' "
                                        f"<UnitDefinitions>; defined units: {known}")
        s_def = found[0]
    if not t_unit or not s_unit:
        if t_unit == s_unit:
            return units.Conversion()
        if "unit" in override and not t_unit:  # the scenario states the unit of what a unitless input gets
            return units.Conversion(1.0, 0.0, s_unit, "", units.override_warning(source, s_unit, units.unit_of(s)))
        return units.Conversion(1.0, 0.0, s_unit or "", t_unit or "",
                                f"{source} [{s_unit or 'no unit'}] -> {target} [{t_unit or 'no unit'}]: one side "
                                f"declares no unit; the value passes unchanged")
    if "unit" not in override:
        s_def = tables[s_alias].get(s_unit, units.UnitDef(s_unit, None))
    t_def = tables[t_alias].get(t_unit, units.UnitDef(t_unit, None))
    try:
        conversion = units.convert(s_def, t_def, relative=units.is_relative(s) or units.is_relative(t))
    except units.UnitError as exc:
        raise sc.err("connections", f"{source} [{s_unit}] -> {target} [{t_unit}]: units differ: {exc}") from None
    if "unit" in override:
        conversion = dataclasses.replace(conversion, warning=units.override_warning(source, s_unit, units.unit_of(s)))
    return conversion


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
    expected = VALUE_TYPES.get(v.type)
    if expected is None:
        raise sc.err(key, f"{name} is of type {v.type}; the master sets only {sorted(VALUE_TYPES)}")
    if (isinstance(value, bool) and v.type != "Boolean") or not isinstance(value, expected):
        raise sc.err(key, f"{name} = {value!r}: {v.type} expected")
    if v.type not in ("Boolean", "String"):
        if not math.isfinite(value):
            raise sc.err(key, f"{name} = {value!r} is not finite")
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        if v.type in INT_RANGES:  # the C type's own range (FMI 3.0 section 2.4.7.4: min/max default to it)
            lo, hi = max(lo, INT_RANGES[v.type][0]), min(hi, INT_RANGES[v.type][1])
        if not lo <= value <= hi:
            raise sc.err(key, f"{name} = {value!r} {v.unit or ''} is out of the declared range [{lo:g}, {hi:g}]")


def _connection_override(source: str, target: str, table: dict):
    """``{ source = "a.x", unit = "N.m" }`` or ``{ source = "a.x", factor = F, offset = O }``."""
    where = f"{source}: [connections] \"{target}\""
    unknown = set(table) - CONNECTION_KEYS
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(CONNECTION_KEYS)}")
    if "unit" in table and ({"factor", "offset"} & set(table)):
        raise ScenarioError(f"{where}: give either unit (the source's real unit) or factor/offset, not both")
    if "unit" in table:
        if not isinstance(table["unit"], str) or not table["unit"]:
            raise ScenarioError(f"{where}: unit must be a unit name defined in an FMU's <UnitDefinitions>")
        return table.get("source"), {"unit": table["unit"]}
    if "factor" not in table and "offset" not in table:
        raise ScenarioError(f"{where}: a connection table needs unit = ... or factor = ... (and offset = ...)")
    override = {"factor": table.get("factor", 1.0), "offset": table.get("offset", 0.0)}
    for k, value in override.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or (k == "factor" and value == 0):
            raise ScenarioError(f"{where}: {k} = {value!r} must be a finite number{' other than 0' if k == 'factor' else ''}")
        override[k] = float(value)
    return table.get("source"), override


def _coupling(sc: Scenario, sim: dict) -> None:
    """[simulation] coupling and extrapolation_order (docs/coupling.md); the order only with "extrapolate".
    The default is "extrapolate" at order 2, the scheme that meets 0.1 % of the fluctuating RMS of the default
    scenario's y_p and T_e at 10 us (docs/coupling.md, "Measured"); "zoh" is what libcosim and OMSimulator do."""
    sc.coupling = sim.get("coupling", "extrapolate")
    if sc.coupling not in COUPLINGS:
        raise sc.err("simulation.coupling", f"= {sc.coupling!r}; allowed: {list(COUPLINGS)}")
    if "extrapolation_order" in sim:
        order = sim["extrapolation_order"]
        if sc.coupling != "extrapolate":
            raise sc.err("simulation.extrapolation_order", 'is read only with coupling = "extrapolate"')
        if type(order) is not int or order not in EXTRAPOLATION_ORDERS:
            raise sc.err("simulation.extrapolation_order", f"= {order!r}; allowed: {list(EXTRAPOLATION_ORDERS)}")
        sc.extrapolation_order = order
    elif sc.coupling == "extrapolate":
        sc.extrapolation_order = 2
    else:
        sc.extrapolation_order = 0  # zoh holds the value as received: order 0 (the metadata says so)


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
