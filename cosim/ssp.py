"""System Structure and Parameterization (SSP 1.0, Modelica Association 2019): a scenario as an ``.ssp`` file and back.

An ``.ssp`` is a zip archive with ``SystemStructure.ssd`` at its root (SSP 1.0 section 4). The export writes

* one ``ssd:Component`` per FMU (``source = "resources/<alias>.fmu"``, the FMU inside the archive), its
  ``ssd:Connectors`` (every variable the scenario uses, with its kind and ``ssc:Real unit``) and a
  ``ssd:ParameterBinding`` to ``resources/<alias>.ssv`` (an ``ssv:ParameterSet`` with the parameter,
  input and start values the scenario gives, typed as the FMU declares them);
* one ``ssd:Connection`` per connection; a scenario's ``factor``/``offset`` or ``unit`` override becomes an
  ``ssc:LinearTransformation`` with ``suppressUnitConversion = "true"`` (SSP 1.0 5.3.4: the transformation
  then replaces the unit conversion), so another tool applies the same map;
* ``ssd:Units`` with the definitions of the connectors' units, ``ssd:DefaultExperiment`` (start time, stop
  time = start + settle + logged duration), and the settings SSP has no element for (step, settle time,
  algorithm, order, seed, logged variables, labels) in an ``ssc:Annotation`` of type ``org.cemg.cosim``.

The import validates the ``.ssd`` and each ``.ssv`` against the SSP 1.0 schemas (the files fmpy ships,
``fmpy.ssp.ssd.validate_tree``), then reads an ``.ssp`` made here or elsewhere into a ``Scenario`` (its text is the equivalent TOML,
recorded in the results): components (FMUs only; nested systems, system connectors and parameter
mappings are refused with their name), connections with their linear transformations, parameter
bindings of the components (``.ssv`` files or inline ``ssv:ParameterValues``), and the annotation. Where
it is missing (an SSP from another tool) the step is the smallest ``DefaultExperiment stepSize`` of the
FMUs, nothing is settled, the logged window is the ``DefaultExperiment`` and every output connector is
logged. An input that an SSP neither connects nor binds keeps its start value (SSP's semantics); a
scenario must say so explicitly (``inputs = { x = "start" }``), and the imported scenario does.
"""
from __future__ import annotations

import json
import math
import shutil
import zipfile
from pathlib import Path
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

from cemg.cosim.scenario import KEEP_START, Scenario, ScenarioError, load_scenario, parse_scenario

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "cemg": "urn:cemg:ssp-annotation:1"}
ANNOTATION_TYPE = "org.cemg.cosim"
SSD_NAME = "SystemStructure.ssd"
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)

# every integer type of FMI 2.0 / 3.0, and Enumeration (by its integer value), is ssc/ssv Integer
SSV_TYPES = {"Real": "Real", "Float64": "Real", "Float32": "Real", "Boolean": "Boolean", "String": "String"}


def _q(tag: str) -> str:
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def _sub(parent, tag: str, **attrs):
    return ET.SubElement(parent, _q(tag), {k: str(v) for k, v in attrs.items() if v is not None})


def _number(value) -> str:
    return repr(float(value))  # shortest text that reads back to the same double


# ------------------------------------------------------------------------------------------------ export

def export_ssp(scenario: Scenario | str | Path, output: str | Path) -> Path:
    """Write ``scenario`` (a Scenario or a TOML file) with its FMUs to the SSP 1.0 archive ``output``."""
    from fmpy import read_model_description

    from cemg.cosim.cosim_master import resolve_fmu
    from cemg.cosim.scenario import connection_conversion, validate
    from cemg.cosim.units import unit_of, unit_table

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    paths = {a: resolve_fmu(sc, a) for a in sc.fmus}
    mds = {a: read_model_description(str(p)) for a, p in paths.items()}
    validate(sc, mds)
    used = {a: set(sc.fmus[a].start_values()) for a in sc.fmus}
    for q in [*(t for t, _ in sc.connections), *(s for _, s in sc.connections), *sc.log]:
        alias, name = q.split(".", 1)
        used[alias].add(name)

    root = ET.Element(_q("ssd:SystemStructureDescription"), {"version": "1.0", "name": Path(sc.source).stem})
    system = _sub(root, "ssd:System", name=Path(sc.source).stem)
    elements = _sub(system, "ssd:Elements")
    ssv_files, units_used = {}, {}
    for alias in sc.fmus:
        md = mds[alias]
        comp = _sub(elements, "ssd:Component", name=alias, type="application/x-fmu-sharedlibrary",
                    source=f"resources/{alias}.fmu", implementation="CoSimulation")
        connectors = _sub(comp, "ssd:Connectors")
        table = unit_table(md)
        for v in md.modelVariables:  # in the FMU's order: the same file for the same scenario
            if v.name not in used[alias]:
                continue
            kind = v.causality if v.causality in ("input", "output", "parameter", "calculatedParameter") else "output"
            c = _sub(connectors, "ssd:Connector", name=v.name, kind=kind)
            unit = unit_of(v)
            _sub(c, f"ssc:{SSV_TYPES.get(v.type, 'Integer')}", **({"unit": unit} if unit and v.type in ("Real", "Float64") else {}))
            if unit and unit in table:
                units_used.setdefault(unit, table[unit])
        values = sc.fmus[alias].start_values()
        if values:
            bindings = _sub(comp, "ssd:ParameterBindings")
            _sub(bindings, "ssd:ParameterBinding", type="application/x-ssp-parameter-set",
                 source=f"resources/{alias}.ssv")
            ssv_files[alias] = _parameter_set(alias, md, values)
    connections = _sub(system, "ssd:Connections") if sc.connections else None
    for target, source in sc.connections:
        (sa, sn), (ta, tn) = source.split(".", 1), target.split(".", 1)
        override = sc.connection_overrides.get(target)
        conn = _sub(connections, "ssd:Connection", startElement=sa, startConnector=sn, endElement=ta,
                    endConnector=tn, **({"suppressUnitConversion": "true"} if override else {}))
        if override:  # the map the scenario asks for, so that the SSP carries it without the override's unit
            m = connection_conversion(sc, mds, target, source)
            _sub(conn, "ssc:LinearTransformation", factor=_number(m.factor), offset=_number(m.offset))
    if units_used:
        units = _sub(root, "ssd:Units")
        for name, u in units_used.items():
            unit = _sub(units, "ssc:Unit", name=name)
            if u.exponents is not None:
                attrs = {b: e for b, e in zip(("kg", "m", "s", "A", "K", "mol", "cd", "rad"), u.exponents) if e}
                _sub(unit, "ssc:BaseUnit", **attrs, factor=_number(u.factor), offset=_number(u.offset))
    _sub(root, "ssd:DefaultExperiment", startTime=_number(sc.start_time_s),
         stopTime=_number(sc.start_time_s + sc.n_settle * sc.step_s + sc.n_log * sc.step_s))
    annotation = _sub(_sub(root, "ssd:Annotations"), "ssc:Annotation", type=ANNOTATION_TYPE)
    settings = _sub(annotation, "cemg:Simulation", step_s=_number(sc.step_s), start_time_s=_number(sc.start_time_s),
                    settle_time_s=_number(sc.settle_time_s), duration_s=_number(sc.duration_s),
                    algorithm=sc.algorithm, order=" ".join(sc.order), seed=sc.seed,
                    description=sc.description or None)
    for alias, spec in sc.fmus.items():
        for name in (n for n, v in spec.inputs.items() if v == KEEP_START):
            _sub(settings, "cemg:KeepStart", variable=f"{alias}.{name}")
    for q in sc.log:
        _sub(settings, "cemg:Log", variable=q)
    for k, v in sc.labels.items():
        _sub(settings, "cemg:Label", name=k, json=json.dumps(v))
    for k, v in sc.extra.items():
        _sub(settings, "cemg:Section", name=k, json=json.dumps(v, sort_keys=True))

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    partial = output.with_name(output.name + ".part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_entry(SSD_NAME), _xml(root))
        for alias, xml in ssv_files.items():
            zf.writestr(_entry(f"resources/{alias}.ssv"), xml)
        for alias, path in paths.items():
            zf.writestr(_entry(f"resources/{alias}.fmu", stored=True), path.read_bytes())
    partial.replace(output)
    return output


def _parameter_set(alias: str, md, values: dict) -> bytes:
    from cemg.cosim.units import unit_of

    variables = {v.name: v for v in md.modelVariables}
    root = ET.Element(_q("ssv:ParameterSet"), {"version": "1.0", "name": alias})
    params = _sub(root, "ssv:Parameters")
    for name, value in values.items():
        v = variables[name]
        kind = SSV_TYPES.get(v.type, "Integer")
        p = _sub(params, "ssv:Parameter", name=name)
        if kind == "Real":
            _sub(p, "ssv:Real", value=_number(value), **({"unit": unit_of(v)} if unit_of(v) else {}))
        elif kind == "Boolean":
            _sub(p, "ssv:Boolean", value="true" if value else "false")
        else:
            _sub(p, f"ssv:{kind}", value=str(value))
    return _xml(root)


def _xml(root) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _entry(name: str, stored: bool = False) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))  # fixed: same scenario, same archive
    info.compress_type = zipfile.ZIP_STORED if stored else zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    return info


# ------------------------------------------------------------------------------------------------ import

def load_ssp(path: str | Path, workdir: str | Path) -> Scenario:
    """The scenario of the SSP archive ``path``, its FMUs extracted under ``workdir`` (which must outlive
    the run). Raises ScenarioError naming the file and the element for what it cannot run."""
    import tomli_w

    path, workdir = Path(path), Path(workdir)
    where = str(path)
    if not path.is_file():
        raise ScenarioError(f"{where}: SSP file does not exist")
    try:
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            if SSD_NAME not in names:
                raise ScenarioError(f"{where}: not an SSP archive: no {SSD_NAME} at its root")
            zf.extractall(workdir)
    except zipfile.BadZipFile as exc:
        raise ScenarioError(f"{where}: not an SSP archive (zip): {exc}") from None
    try:
        root = ET.parse(workdir / SSD_NAME).getroot()
    except ET.ParseError as exc:
        raise ScenarioError(f"{where}: {SSD_NAME} is not valid XML: {exc}") from None
    _check_schema(where, workdir / SSD_NAME, "SystemStructureDescription.xsd")
    if root.tag != _q("ssd:SystemStructureDescription"):
        raise ScenarioError(f"{where}: {SSD_NAME}: root element {root.tag} is not an SSP 1.0 "
                            f"ssd:SystemStructureDescription ({NS['ssd']})")
    system = root.find("ssd:System", NS)
    if system is None:
        raise ScenarioError(f"{where}: {SSD_NAME} has no ssd:System")
    if system.find("ssd:Connectors", NS) is not None and len(system.find("ssd:Connectors", NS)):
        raise ScenarioError(f"{where}: system {system.get('name')!r} has its own connectors; only a flat system "
                            f"of FMU components can be run")

    fmus, outputs = {}, []
    for elem in (system.find("ssd:Elements", NS) or []):
        name = elem.get("name")
        if elem.tag != _q("ssd:Component"):
            raise ScenarioError(f"{where}: element {name!r} is a {elem.tag.split('}')[1]}; only FMU components "
                                f"can be run (no nested systems or signal dictionaries)")
        kind = elem.get("type", "application/x-fmu-sharedlibrary")
        if kind != "application/x-fmu-sharedlibrary":
            raise ScenarioError(f"{where}: component {name!r} has type {kind!r}; only FMUs "
                                f"(application/x-fmu-sharedlibrary) can be run")
        fmu = _local_file(where, workdir, elem.get("source"), f"component {name!r} source")
        spec = {"fmu": fmu.relative_to(workdir.resolve()).as_posix(), "path": str(fmu)}
        values = {}
        for binding in elem.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            values.update(_binding_values(where, workdir, binding, name))
        if values:
            spec["values"] = values
        fmus[name] = spec
        outputs += [f"{name}.{c.get('name')}" for c in elem.findall("ssd:Connectors/ssd:Connector", NS)
                    if c.get("kind") == "output"]
    if not fmus:
        raise ScenarioError(f"{where}: system {system.get('name')!r} has no components")

    connections = {}
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        start, end = c.get("startElement"), c.get("endElement")
        if start is None or end is None:
            raise ScenarioError(f"{where}: connection {c.get('startConnector')!r} -> {c.get('endConnector')!r} "
                                f"reaches a system connector; only component-to-component connections can be run")
        source, target = f"{start}.{c.get('startConnector')}", f"{end}.{c.get('endConnector')}"
        transform = c.find("ssc:LinearTransformation", NS)
        others = [t.tag for t in c if t.tag.endswith("MappingTransformation")]
        if others:
            raise ScenarioError(f"{where}: connection {source} -> {target}: {others[0].split('}')[1]} is not "
                                f"supported (Real connections only)")
        if transform is not None:
            connections[target] = {"source": source, "factor": float(transform.get("factor", 1.0)),
                                   "offset": float(transform.get("offset", 0.0))}
        else:
            connections[target] = source

    settings = root.find(f"ssd:Annotations/ssc:Annotation[@type='{ANNOTATION_TYPE}']/cemg:Simulation", NS)
    experiment = root.find("ssd:DefaultExperiment", NS)
    doc = {"simulation": {}, "fmus": {}, "connections": connections, "log": {}}
    sim = doc["simulation"]
    keep_start = set()
    if settings is not None:
        for key in ("step_s", "start_time_s", "settle_time_s", "duration_s"):
            sim[key] = float(settings.get(key))
        sim["algorithm"] = settings.get("algorithm", "gauss-seidel")
        sim["order"] = settings.get("order", "").split()
        sim["seed"] = int(settings.get("seed", 0))
        if settings.get("description"):
            sim["description"] = settings.get("description")
        keep_start = {e.get("variable") for e in settings.findall("cemg:KeepStart", NS)}
        doc["log"]["variables"] = [e.get("variable") for e in settings.findall("cemg:Log", NS)]
        labels = {e.get("name"): json.loads(e.get("json")) for e in settings.findall("cemg:Label", NS)}
        if labels:
            doc["labels"] = labels
        for e in settings.findall("cemg:Section", NS):
            doc[e.get("name")] = json.loads(e.get("json"))
    else:
        t0 = float(experiment.get("startTime", 0.0)) if experiment is not None else 0.0
        if experiment is None or experiment.get("stopTime") is None:
            raise ScenarioError(f"{where}: no ssd:DefaultExperiment stopTime and no {ANNOTATION_TYPE} annotation: "
                                f"the simulated time is not known")
        sim.update(start_time_s=t0, duration_s=float(experiment.get("stopTime")) - t0,
                   step_s=_default_step(where, fmus))
        doc["log"]["variables"] = outputs
    for alias, spec in fmus.items():
        entry = doc["fmus"][alias] = {"fmu": spec["fmu"]}  # relative to the extracted archive
        by_kind = _split_values(where, alias, spec)
        entry.update({k: v for k, v in by_kind.items() if v})
        connected = {t.split(".", 1)[1] for t in connections if t.split(".", 1)[0] == alias}
        inputs = entry.setdefault("inputs", {})
        for name in _inputs_of(spec["path"]):
            if name not in connected and name not in inputs:
                if settings is None or f"{alias}.{name}" in keep_start:
                    inputs[name] = KEEP_START
    text = f"# scenario read from {path.name} (SSP 1.0)\n" + tomli_w.dumps(doc)
    return parse_scenario(text, source=where, base_dir=workdir.resolve())


def _check_schema(where: str, path: Path, schema: str) -> None:
    """Validate a file against the SSP 1.0 schema that fmpy ships (``fmpy.ssp.ssd.validate_tree``)."""
    from fmpy.ssp.ssd import validate_tree
    from lxml import etree

    try:
        validate_tree(etree.parse(str(path)).getroot(), schema)
    except Exception as exc:  # fmpy raises a bare Exception with every schema error in its message
        lines = str(exc).splitlines()
        raise ScenarioError(f"{where}: {path.name} is not valid SSP 1.0 ({schema}): "
                            f"{'; '.join(lines[1:4]) or lines[0]}") from None


def _default_step(where: str, fmus: dict) -> float:
    from fmpy import read_model_description

    steps = []
    for spec in fmus.values():
        de = read_model_description(spec["path"]).defaultExperiment
        if de is not None and de.stepSize is not None:
            steps.append(float(de.stepSize))
    if not steps:
        raise ScenarioError(f"{where}: no {ANNOTATION_TYPE} annotation and no FMU gives a DefaultExperiment "
                            f"stepSize: the communication step is not known")
    return min(steps)


def _inputs_of(fmu: str) -> list:
    from fmpy import read_model_description

    return [v.name for v in read_model_description(fmu).modelVariables if v.causality == "input"]


def _split_values(where: str, alias: str, spec: dict) -> dict:
    """The bound values by what the FMU says they are: parameters, inputs, other start values."""
    from fmpy import read_model_description

    from cemg.cosim.units import unit_of

    variables = {v.name: v for v in read_model_description(spec["path"]).modelVariables}
    out = {"parameters": {}, "inputs": {}, "start": {}}
    for name, (value, unit) in spec.get("values", {}).items():
        v = variables.get(name)
        if v is None:
            raise ScenarioError(f"{where}: component {alias!r}: a parameter binding names {name!r}, which its FMU "
                                f"does not have")
        if unit and unit != (unit_of(v) or unit):
            # SSP 1.0 allows a value in another unit; converting bound values is not implemented, so refuse
            # rather than set a number in the wrong unit
            raise ScenarioError(f"{where}: component {alias!r}: parameter {name!r} is given in [{unit}] but its FMU "
                                f"declares [{unit_of(v)}]; give the value in [{unit_of(v)}]")
        out["parameters" if v.causality == "parameter" else "inputs" if v.causality == "input" else "start"][name] = value
    return out


def _local_file(where: str, workdir: Path, ref: str | None, what: str) -> Path:
    """A file named by a URI relative to the .ssd (SSP 1.0 section 2.3: the archive's root)."""
    if not ref:
        raise ScenarioError(f"{where}: {what} is missing")
    url = urlparse(ref)
    if url.scheme not in ("", "file"):
        raise ScenarioError(f"{where}: {what} = {ref!r}: only files inside the archive can be used")
    path = (workdir / unquote(url.path).lstrip("/")).resolve()
    if workdir.resolve() not in path.parents or not path.is_file():
        raise ScenarioError(f"{where}: {what} = {ref!r} is not a file inside the archive")
    return path


def _binding_values(where: str, workdir: Path, binding, alias: str) -> dict:
    """name -> (value, unit) of one ssd:ParameterBinding (an .ssv file or inline ssv:ParameterValues)."""
    if binding.find("ssd:ParameterMapping", NS) is not None:
        raise ScenarioError(f"{where}: component {alias!r}: parameter mappings (.ssm) are not supported")
    if binding.get("sourceBase", "SSD") != "SSD":
        raise ScenarioError(f"{where}: component {alias!r}: a parameter binding with sourceBase = "
                            f"{binding.get('sourceBase')!r} (a file inside the FMU) is not supported")
    if binding.get("source"):
        ssv = _local_file(where, workdir, binding.get("source"), f"component {alias!r} parameter binding")
        try:
            pset = ET.parse(ssv).getroot()
        except ET.ParseError as exc:
            raise ScenarioError(f"{where}: {ssv.name} is not valid XML: {exc}") from None
        _check_schema(where, ssv, "SystemStructureParameterValues.xsd")
    else:
        pset = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
        if pset is None:
            return {}
    prefix = binding.get("prefix", "")
    out = {}
    for p in pset.findall("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        if prefix and name.startswith(prefix):
            name = name[len(prefix):]
        value = next(iter(p), None)
        if value is None:
            raise ScenarioError(f"{where}: component {alias!r}: parameter {name!r} has no value element")
        kind, text = value.tag.split("}")[1], value.get("value")
        try:
            if kind == "Real":
                number = float(text)
                if not math.isfinite(number):
                    raise ValueError("not finite")
                out[name] = (number, value.get("unit"))
            elif kind in ("Integer", "Enumeration"):
                out[name] = (int(text), None)
            elif kind == "Boolean":
                if text.strip().lower() not in ("true", "false", "1", "0"):
                    raise ValueError("not true or false")
                out[name] = (text.strip().lower() in ("true", "1"), None)
            elif kind == "String":
                out[name] = (text, None)
            else:
                raise ScenarioError(f"{where}: component {alias!r}: parameter {name!r} of type {kind} is not supported")
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"{where}: component {alias!r}: parameter {name!r}: ssv:{kind} value {text!r} "
                                f"cannot be read ({exc})") from None
    return out


def run_ssp(path: str | Path, output: str | Path | None = None, progress: bool = True, write: bool = True,
            loop: str | None = None, observers: list | None = None):
    """Run an SSP archive like a scenario (``cemg simulate system.ssp``); returns the DataFrame."""
    import tempfile

    from cemg.cosim.cosim_master import run_scenario

    workdir = Path(tempfile.mkdtemp(prefix="cemg_ssp_"))
    try:
        return run_scenario(load_ssp(path, workdir), output=output, progress=progress, write=write, loop=loop,
                            observers=observers)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
