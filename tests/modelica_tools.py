"""Helpers of the Modelica tests (tests/modelica/test_modelica*.py): read the public interface of the Modelica models
and of the FMUs' model descriptions, compare them, and run the Modelica front end (rumoca).

The interface reader is a deliberately small, strict reader of the declarations of one Modelica class (one
``.mo`` file per class, as the package ``modelica/CEMG`` is laid out): it needs no Modelica tool, so the drift
check between the Modelica sources and the FMUs runs everywhere. ``test_modelica_interface`` checks this reader
against rumoca's own view of the same models when rumoca is installed.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
MODELICA_DIR = REPO_ROOT / "modelica"
PACKAGE_DIR = MODELICA_DIR / "CEMG"
FMU_DIR = REPO_ROOT / "fmu"

# The only spelling differences allowed between a Modelica unit string and the FMU's: the Modelica
# language (and the MSL, Modelica.Units.SI.Resistance) spells the ohm "Ohm".
UNIT_ALIASES = {"Ohm": "ohm", "Ohm/s": "ohm/s"}

FRONT_END = "rumoca"
FRONT_END_REQUIREMENT = "rumoca==0.10.2"


# ---------------------------------------------------------------------------------------------------------
# Modelica declarations
# ---------------------------------------------------------------------------------------------------------
@dataclass
class Declaration:
    name: str
    type: str                 # Real, Integer, Boolean, String, or a class name
    prefix: str               # parameter, constant, input, output or "" (a plain variable)
    modifiers: dict = field(default_factory=dict)   # unit, min, max, start, ... (raw text)
    binding: str | None = None                       # raw text after '='
    description: str | None = None
    final: bool = False
    protected: bool = False

    @property
    def unit(self) -> str | None:
        u = self.modifiers.get("unit")
        return None if u is None else _unquote(u)

    def value(self):
        """The default: the binding for parameters, the start value otherwise (None when absent)."""
        raw = self.binding if self.binding is not None else self.modifiers.get("start")
        return None if raw is None else literal(raw)


def _string_end(text: str, i: int) -> int:
    """Index of the closing quote of the Modelica string that opens at ``text[i]``."""
    j = i + 1
    while j < len(text) and text[j] != '"':
        j += 2 if text[j] == "\\" else 1
    return j


def _strip_comments(text: str) -> str:
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            j = _string_end(text, i)
            out.append(text[i:j + 1])
            i = j + 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i)
            i = n if j < 0 else j + 2
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _split_top(text: str, sep: str) -> list[str]:
    """Split at ``sep`` outside strings and brackets."""
    parts, depth, cur, i, n = [], 0, [], 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            j = _string_end(text, i)
            cur.append(text[i:j + 1])
            i = j + 1
            continue
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        if c == sep and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(c)
        i += 1
    parts.append("".join(cur))
    return parts


def _unquote(s: str) -> str:
    s = s.strip()
    if len(s) >= 2 and s[0] == s[-1] == '"':
        return s[1:-1].replace('\\"', '"').replace("\\\\", "\\")
    return s


def literal(raw: str):
    """A Modelica literal as a Python value (float, int, bool or str); anything else stays raw text."""
    s = raw.strip()
    if s.startswith('"'):
        return _unquote(s)
    if s in ("true", "false"):
        return s == "true"
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


_SECTION = re.compile(r"\b(equation|initial\s+equation|algorithm|initial\s+algorithm|annotation)\b")
_HEAD = re.compile(
    r"^(?P<final>final\s+)?(?P<prefix>(?:parameter|constant|input|output)\s+)?"
    r"(?P<type>[A-Za-z_][\w.]*)\s+(?P<name>[A-Za-z_]\w*)\s*(?P<dims>\[[^\]]*\])?\s*")


def _scan(text: str, i: int, stop) -> int:
    """Index of the first character at bracket depth 0 outside strings from ``i`` for which ``stop(text, k)``
    holds (len(text) if none)."""
    depth, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            i += 1
            while i < n and text[i] != '"':
                i += 2 if text[i] == "\\" else 1
            i += 1
            continue
        if depth == 0 and stop(text, i):
            return i
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        i += 1
    return n


def _parse_declaration(s: str):
    """(head match, modifiers text, binding text, description) of one declaration, or None."""
    h = _HEAD.match(s)
    if not h:
        return None
    rest = s[h.end():]
    mods = None
    if rest.startswith("("):
        close = _scan(rest, 1, lambda t, k: t[k] == ")")
        if close >= len(rest):
            return None
        mods, rest = rest[1:close], rest[close + 1:].strip()
    ann = _scan(rest, 0, lambda t, k: t.startswith("annotation", k) and (k == 0 or not t[k - 1].isalnum()))
    rest = rest[:ann].strip()
    desc = None
    if rest.endswith('"'):   # the last string literal at depth 0 is the description, unless it is the binding
        starts, k, n = [], 0, len(rest)
        while k < n:
            if rest[k] == '"':
                st = k
                k += 1
                while k < n and rest[k] != '"':
                    k += 2 if rest[k] == "\\" else 1
                starts.append((st, k))
            k += 1
        st, en = starts[-1]
        if en == n - 1 and rest[:st].strip() != "=":   # '= "text"' alone is a binding, not a description
            desc, rest = rest[st:], rest[:st].strip()
    binding = None
    if rest.startswith("="):
        binding = rest[1:].strip()
    elif rest:
        return None
    return h, mods, binding, desc


def class_declarations(path: Path, class_name: str | None = None) -> list[Declaration]:
    """The component declarations of the class in ``path`` (public and protected, no equations).

    ``extends``, ``replaceable``/``redeclare`` class declarations and nested classes are skipped; a
    declaration this reader cannot understand raises ``ValueError`` naming it (so the drift test cannot
    silently miss a variable)."""
    text = _strip_comments(Path(path).read_text())
    name = class_name or Path(path).stem
    m = re.search(rf"\b(?:partial\s+)?(?:model|block|class)\s+{re.escape(name)}\b\s*(\"(?:[^\"\\]|\\.)*\")?", text)
    if not m:
        raise ValueError(f"{path}: no model {name}")
    body_start = m.end()
    end = re.search(rf"\bend\s+{re.escape(name)}\s*;", text)
    body = text[body_start:end.start() if end else len(text)]
    sec = _SECTION.search(body)
    decl_text = body[:sec.start()] if sec else body
    decls: list[Declaration] = []
    protected = False
    for stmt in _split_top(decl_text, ";"):
        s = " ".join(stmt.split())
        if not s:
            continue
        while True:   # visibility keywords precede the next declaration in the same statement
            mm = re.match(r"^(public|protected)\b\s*", s)
            if not mm:
                break
            protected = mm.group(1) == "protected"
            s = s[mm.end():]
        if not s or re.match(r"^(extends|import|replaceable|redeclare|encapsulated|partial|model|function|"
                             r"record|block|package|connector|type|class)\b", s):
            continue
        parsed = _parse_declaration(s)
        if not parsed:
            raise ValueError(f"{path}: cannot read the declaration {s!r}")
        d, mods_text, binding, desc = parsed
        mods = {}
        if mods_text:
            for item in _split_top(mods_text, ","):
                item = item.strip()
                item = re.sub(r"^(each|final)\s+", "", item)
                if "=" in item:
                    k, v = item.split("=", 1)
                    mods[k.strip()] = v.strip()
        decls.append(Declaration(
            name=d.group("name"), type=d.group("type"), prefix=(d.group("prefix") or "").strip(),
            modifiers=mods, binding=binding, description=_unquote(desc) if desc else None,
            final=bool(d.group("final")), protected=protected))
    return decls


def model_file(model: str) -> Path:
    """``CEMG.GearPair`` -> modelica/CEMG/GearPair.mo"""
    parts = model.split(".")
    return MODELICA_DIR.joinpath(*parts[:-1], parts[-1] + ".mo")


def public_interface(model: str, path: Path | None = None) -> dict[str, Declaration]:
    """Public parameters, inputs and outputs of a Modelica model, by name (``path``: read that file instead
    of the model's own)."""
    decls = class_declarations(path or model_file(model), model.split(".")[-1])
    return {d.name: d for d in decls if not d.protected and d.prefix in ("parameter", "input", "output")}


# ---------------------------------------------------------------------------------------------------------
# FMU model descriptions
# ---------------------------------------------------------------------------------------------------------
@dataclass
class FmuVariable:
    name: str
    causality: str
    type: str
    unit: str | None
    start: object
    min: float | None
    max: float | None
    description: str | None


def fmu_model_description(fmu_name: str) -> ET.Element:
    """The root of the modelDescription.xml of the built FMU ``fmu_name`` (generated at build time from the C
    variable table; built first if the cache holds no archive of the current sources)."""
    import zipfile

    from cemg.fmus.builder import ensure_fmu

    with zipfile.ZipFile(ensure_fmu(fmu_name)) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def fmu_variables(fmu_name: str) -> dict[str, FmuVariable]:
    """Parameters, inputs and outputs of the built FMU's modelDescription.xml."""
    root = fmu_model_description(fmu_name)
    out = {}
    for sv in root.iter("ScalarVariable"):
        caus = sv.get("causality", "local")
        if caus not in ("parameter", "calculatedParameter", "input", "output"):
            continue
        (t,) = list(sv)
        start = t.get("start")
        if start is not None:
            if t.tag == "Real":
                start = float(start)
            elif t.tag == "Integer":
                start = int(start)
            elif t.tag == "Boolean":
                start = start in ("true", "1")
        out[sv.get("name")] = FmuVariable(
            name=sv.get("name"), causality=caus, type=t.tag, unit=t.get("unit"), start=start,
            min=float(t.get("min")) if t.get("min") is not None else None,
            max=float(t.get("max")) if t.get("max") is not None else None,
            description=sv.get("description"))
    return out


def _num(raw):
    v = literal(raw) if isinstance(raw, str) else raw
    if isinstance(v, str):
        try:
            return float(eval(v, {"__builtins__": {}}, {}))   # simple constant arithmetic like 2e5, -1e5
        except Exception:
            return v
    return v


def interface_mismatches(fmu_name: str, model: str, path: Path | None = None) -> list[str]:
    """Every difference between an FMU's parameters/inputs/outputs and the Modelica model's declarations:
    missing or extra names, causality, type, unit, default (start) value, min, max and description."""
    fv = fmu_variables(fmu_name)
    mv = public_interface(model, path)
    problems = []
    for name in sorted(set(mv) - set(fv)):
        problems.append(f"{model}.{name}: declared {mv[name].prefix} in Modelica, not in the FMU {fmu_name}")
    for name, f in fv.items():
        d = mv.get(name)
        where = f"{model}.{name}"
        if d is None:
            problems.append(f"{where}: FMU {fmu_name} has {f.causality} {name!r}, the Modelica model has no public "
                            f"parameter/input/output of that name")
            continue
        # an FMU's calculatedParameter is a final parameter (bound to an expression of other parameters)
        caus = "calculatedParameter" if d.prefix == "parameter" and d.final else d.prefix
        if caus != f.causality:
            problems.append(f"{where}: causality {'final ' if d.final else ''}{d.prefix!r} in Modelica, "
                            f"{f.causality!r} in the FMU")
        if d.type != f.type:
            problems.append(f"{where}: type {d.type} in Modelica, {f.type} in the FMU")
        mu = UNIT_ALIASES.get(d.unit, d.unit) if d.unit else None
        if f.type == "Real" and (mu or None) != (f.unit or None):
            problems.append(f"{where}: unit {d.unit!r} in Modelica, {f.unit!r} in the FMU")
        if f.causality in ("parameter", "input") and f.start is not None:
            mval = d.value()
            if f.type in ("Real", "Integer"):
                mval = _num(mval) if mval is not None else None
                ok = isinstance(mval, (int, float)) and not isinstance(mval, bool) and \
                    np.isclose(float(mval), float(f.start), rtol=1e-12, atol=0.0)
            else:
                ok = mval == f.start
            if not ok:
                problems.append(f"{where}: default {mval!r} in Modelica, start {f.start!r} in the FMU")
        for attr in ("min", "max"):
            fa = getattr(f, attr)
            ma = d.modifiers.get(attr)
            if fa is not None and f.causality in ("parameter", "input"):
                mav = _num(ma) if ma is not None else None
                if not (isinstance(mav, (int, float)) and np.isclose(float(mav), fa, rtol=1e-12, atol=0.0)):
                    problems.append(f"{where}: {attr} {ma!r} in Modelica, {fa!r} in the FMU")
        if (d.description or "") != (f.description or ""):
            problems.append(f"{where}: description {d.description!r} in Modelica, {f.description!r} in the FMU")
    return problems


# ---------------------------------------------------------------------------------------------------------
# The front end
# ---------------------------------------------------------------------------------------------------------
def rumoca_or_skip():
    """The rumoca module, or a pytest skip that says how to get it."""
    import pytest

    try:
        import rumoca
    except ImportError:
        pytest.skip(f"the Modelica front end is not installed: pip install {FRONT_END_REQUIREMENT} "
                    f"(in the project's test extras)")
    return rumoca


def load_model(rumoca, model: str | None = None, source: str | None = None):
    """Compile a model of the package (``model='CEMG.InductionMotor'``) or a Modelica source text that uses
    it (``source='model X ... end X;', model='X'``). A fresh session each time (a session caches classes)."""
    session = rumoca.Session(roots=[str(MODELICA_DIR)])
    if source is not None:
        return session.loads(source, model=model)
    return session.load(str(model_file(model)), model=model)


def all_classes() -> list[str]:
    """Every class of the package, by qualified name (from the file tree: one class per .mo file)."""
    names = []
    for p in sorted(PACKAGE_DIR.rglob("*.mo")):
        rel = p.relative_to(MODELICA_DIR).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "package":
            parts = parts[:-1]
        names.append(".".join(parts))
    return names


def class_kind(qualified: str) -> str:
    """'model', 'package', 'function', ... of a class of the package."""
    parts = qualified.split(".")
    p = MODELICA_DIR.joinpath(*parts, "package.mo")
    if not p.is_file():
        p = MODELICA_DIR.joinpath(*parts[:-1], parts[-1] + ".mo")
    text = _strip_comments(p.read_text())
    m = re.search(rf"\b((?:partial\s+|pure\s+|impure\s+|operator\s+)*)(model|block|package|function|record|"
                  rf"connector|type|class)\s+{re.escape(parts[-1])}\b", text)
    if not m:
        raise ValueError(f"{p}: no class {parts[-1]}")
    return ("partial " if "partial" in m.group(1) else "") + m.group(2)


# ---------------------------------------------------------------------------------------------------------
# Mesh stiffness tables for the Modelica side
# ---------------------------------------------------------------------------------------------------------
TABLE_DIR = REPO_ROOT / "fmu" / "GearPair" / "resources"


def reduce_rows(table) -> np.ndarray:
    """K, a, b per row of a StiffnessTable, with row n repeating row 0: the FMU's reduction
    (a = sum k_i sgn(s_i)/sum k_i, b = sum k_i sgn(s_i) s_i/sum k_i, 0 where sum k_i = 0)."""
    k, s = np.asarray(table.k_pairs, float), np.asarray(table.s_pairs, float)
    sk = k.sum(axis=1)
    safe = np.where(sk > 0, sk, 1.0)
    a = np.where(sk > 0, (k * np.sign(s)).sum(axis=1) / safe, 0.0)
    b = np.where(sk > 0, (k * np.sign(s) * s).sum(axis=1) / safe, 0.0)
    kab = np.column_stack([table.k_mesh, a, b])
    return np.vstack([kab, kab[:1]])


def lookup(kab: np.ndarray, theta) -> tuple:
    """K, dK/dtheta, a, b at ``theta``: the FMU's table_lookup (linear, periodic, cell found by one multiply)."""
    n = kab.shape[0] - 1
    inv = n / (2 * np.pi)
    u = np.asarray(theta, float) * inv
    u = u - n * np.floor(u / n)
    j = np.clip(u.astype(int), 0, n - 1)
    f = u - j
    k0, k1 = kab[j], kab[j + 1]
    val = k0 + f[..., None] * (k1 - k0)
    return val[..., 0], (k1[..., 0] - k0[..., 0]) * inv, val[..., 1], val[..., 2]


def downsample(table, step: int):
    """Every ``step``-th row of a table (still a valid table on the coarser uniform grid)."""
    from cemg.stiffness.table_file import StiffnessTable

    n = table.n_points // step
    return StiffnessTable(theta_p=2 * np.pi * np.arange(n) / n, k_mesh=table.k_mesh[:n * step:step].copy(),
                          k_pairs=table.k_pairs[:n * step:step].copy(), s_pairs=table.s_pairs[:n * step:step].copy(),
                          header=dict(table.header),
                          e_pairs=None if table.e_pairs is None else table.e_pairs[:n * step:step].copy())


def table_rows(table) -> np.ndarray:
    """The data rows of a table as the file holds them: theta, k_mesh, k_1, s_1, ..., k_n, s_n."""
    cols = [table.theta_p, table.k_mesh]
    for i in range(table.n_pairs):
        cols += [table.k_pairs[:, i], table.s_pairs[:, i]]
    return np.column_stack(cols)


def modelica_matrix(a: np.ndarray) -> str:
    """A numpy matrix as a Modelica matrix literal (full double precision)."""
    return "[" + "; ".join(", ".join(repr(float(v)) for v in row) for row in np.atleast_2d(a)) + "]"


def reduced_stiffness_source(kab: np.ndarray, name: str = "Stiffness", k_mean: float | None = None) -> str:
    """A mesh stiffness source (a model extending CEMG.MeshStiffness.PartialMeshStiffness) with the reduced rows
    as a literal and the package's interpolation function: what CEMG.MeshStiffness.Table computes, without its
    parameter-time reduction, which rumoca 0.10.2 re-evaluates at every right-hand-side call (too slow for the
    hundreds of rows of a real table)."""
    km = float(np.mean(kab[:-1, 0])) if k_mean is None else k_mean
    return f"""  model {name}
    extends CEMG.MeshStiffness.PartialMeshStiffness(final k_mean = {km!r}, crack_level = 0);
    parameter Real Kab[:, 3] = {modelica_matrix(kab)};
  equation
    (K, dK, a, b) = CEMG.MeshStiffness.interpolate(Kab, theta_p);
    k = {{0}}; dk = {{0}}; e = {{0}}; de = {{0}}; sg = {{0}}; ss = {{0}};
  end {name};
"""


def pair_rows(table) -> np.ndarray:
    """k_1..k_n, e_1..e_n, sgn(s_1)..sgn(s_n), sgn(s_1) s_1..sgn(s_n) s_n per row of a StiffnessTable, row n
    repeating row 0: what the FMU's reader keeps per pair for a v2 table (cemg_stiffness_table.c) and
    CEMG.MeshStiffness.pairRows computes."""
    k, s = np.asarray(table.k_pairs, float), np.asarray(table.s_pairs, float)
    e = np.asarray(table.deviations, float)
    sg = np.sign(s)
    p = np.hstack([k, e, sg, sg * s])
    return np.vstack([p, p[:1]])


def pair_stiffness_source(table, name: str = "Stiffness") -> str:
    """reduced_stiffness_source with the per-pair rows too (CEMG.MeshStiffness.interpolatePairs), for a table with
    profile deviations: what CEMG.MeshStiffness.Table(version = 2) computes, the rows given as literals."""
    kab, p = reduce_rows(table), pair_rows(table)
    n = table.n_pairs
    deviations = "true" if table.has_deviations else "false"
    return f"""  model {name}
    extends CEMG.MeshStiffness.PartialMeshStiffness(final k_mean = {float(np.mean(kab[:-1, 0]))!r}, crack_level = 0,
      final n_pairs = {n}, final deviations = {deviations});
    parameter Real Kab[:, 3] = {modelica_matrix(kab)};
    parameter Real P[:, {4 * n}] = {modelica_matrix(p)};
  equation
    (K, dK, a, b) = CEMG.MeshStiffness.interpolate(Kab, theta_p);
    (k, dk, e, de, sg, ss) = CEMG.MeshStiffness.interpolatePairs(P, theta_p);
  end {name};
"""


# ---------------------------------------------------------------------------------------------------------
# What the front end cannot compile
# ---------------------------------------------------------------------------------------------------------
@dataclass
class FrontEndLimit:
    """A construct a model needs that the front end cannot compile: ``marker`` is a piece of the front end's
    error message, ``what`` names the construct, ``instead`` says what the test checks in its place."""
    marker: str
    what: str
    instead: str


EXTERNAL_OBJECT = FrontEndLimit(
    marker="has unsupported type `ExternalTable`",
    what="the external object CEMG.MeshStiffness.ExternalTable (MLS 12.9.7, ExternalObject with C constructor), "
         "which reads the stiffness table file",
    instead="MeshStiffness redeclared as CEMG.MeshStiffness.Table (the rows as a matrix, pure Modelica); the C "
            "reader is tested by tests/modelica/test_modelica_table.py")

_TABLE = "CEMG.MeshStiffness.Table(table = [0, 3e8, 1.5e8, -1e-3, 1.5e8, 2e-3; 1.5707963267948966, 3.1e8, 3.1e8, " \
         "0, 0, 0; 3.141592653589793, 3.2e8, 1.6e8, 1e-3, 1.6e8, -2e-3; 4.71238898038469, 3.1e8, 3.1e8, 0, 0, 0])"

# qualified model -> (limit, (name, source) of the variant that the front end checks instead); the variants
# extend the model, so that the top-level names are the same
FRONT_END_LIMITS: dict[str, tuple[FrontEndLimit, tuple[str, str]]] = {
    "CEMG.GearPair": (EXTERNAL_OBJECT, ("GearPairWithMatrixTable", f"""model GearPairWithMatrixTable
  model S = {_TABLE};
  extends CEMG.GearPair(redeclare model MeshStiffness = S);
end GearPairWithMatrixTable;""")),
    "CEMG.CoupledGearbox": (EXTERNAL_OBJECT, ("CoupledGearboxWithMatrixTable", f"""model CoupledGearboxWithMatrixTable
  model S = {_TABLE};
  extends CEMG.CoupledGearbox(redeclare model MeshStiffness = S);
end CoupledGearboxWithMatrixTable;""")),
    "CEMG.MeshStiffness.TableFile": (FrontEndLimit(EXTERNAL_OBJECT.marker, EXTERNAL_OBJECT.what,
                                                   "CEMG.MeshStiffness.Table, the same interface with the rows as a "
                                                   "matrix"), ("TableInstead", f"""model TableInstead
  extends {_TABLE};
end TableInstead;""")),
}


def front_end_interface(rumoca, model: str) -> dict[str, tuple[str, str | None, float | None]]:
    """name -> (kind, unit, value) of the top-level variables as rumoca sees them; kind is parameter, input,
    output, state or algebraic (outputs that are states are reported as states by rumoca). A model listed in
    FRONT_END_LIMITS is read through its variant."""
    if model in FRONT_END_LIMITS:
        name, source = FRONT_END_LIMITS[model][1]
        m = load_model(rumoca, name, source)
    else:
        m = load_model(rumoca, model)
    out = {}
    for kind, view in (("state", m.states), ("algebraic", m.algebraics), ("output", m.outputs),
                       ("input", m.inputs)):
        for v in view:
            out[v.name] = (kind, v.unit, None)
    for p in m.parameters:
        out[p.name] = ("parameter", p.unit, p.value)
    return out


def fmu_default_experiment(fmu_name: str) -> dict[str, float]:
    root = fmu_model_description(fmu_name)
    de = root.find("DefaultExperiment")
    return {} if de is None else {k: float(v) for k, v in de.attrib.items()}


def modelica_experiment(model: str) -> dict[str, float]:
    """StartTime, StopTime, Interval of the model's experiment annotation, as FMI names them."""
    text = _strip_comments(model_file(model).read_text())
    m = re.search(r"\bexperiment\s*\(([^)]*)\)", text)
    if not m:
        return {}
    names = {"StartTime": "startTime", "StopTime": "stopTime", "Interval": "stepSize", "Tolerance": "tolerance"}
    out = {}
    for item in _split_top(m.group(1), ","):
        k, v = (x.strip() for x in item.split("=", 1))
        out[names.get(k, k)] = float(v)
    return out
