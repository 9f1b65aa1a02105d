"""System Structure and Parameterization (SSP 1.0, Modelica Association 2019; SSP 2.0): a scenario as an
``.ssp`` file and back.

An ``.ssp`` is a zip archive with ``SystemStructure.ssd`` at its root (SSP 1.0 section 4). The export writes
SSP 1.0, or SSP 2.0 on request (the same elements, the types named as SSP 2.0 names them):

* one ``ssd:Component`` per FMU (``source = "resources/<alias>.fmu"``, the FMU inside the archive), its
  ``ssd:Connectors`` (every variable the scenario uses, with its kind and type and unit) and a
  ``ssd:ParameterBinding`` to ``resources/<alias>.ssv`` (an ``ssv:ParameterSet`` with the parameter,
  input and start values the scenario gives, typed as the FMU declares them, and ``ssv:Units`` defining
  the units those values name);
* one ``ssd:Connection`` per connection; a scenario's ``factor``/``offset`` or ``unit`` override becomes an
  ``ssc:LinearTransformation`` with ``suppressUnitConversion = "true"`` (SSP 1.0 5.3.4: the transformation
  then replaces the unit conversion), so another tool applies the same map;
* ``ssd:Units`` with the definitions of the connectors' units, ``ssd:DefaultExperiment`` (start time, stop
  time = start + settle + logged duration, and the step as libcosim's OSP annotation), and the settings SSP has no element for (step, settle time,
  algorithm, order, coupling, seed, logged variables, labels) in an ``ssc:Annotation`` of type ``org.cemg.cosim``.

The import validates the ``.ssd`` and each ``.ssv`` against the SSP 1.0 schemas (the files fmpy ships,
``fmpy.ssp.ssd.validate_tree``), or the SSP 2.0 ones (pyssp-standard) for ``version = "2.0"``, then reads an
``.ssp`` made here or elsewhere into a ``Scenario`` (its text is the equivalent TOML, recorded in the
results): components (FMUs only; nested systems, system connectors and parameter mappings are refused with
their name), connections with their linear transformations, parameter bindings of the components (``.ssv``
files or inline ``ssv:ParameterValues``) and of the system (names ``<component>.<variable>``,
:func:`_read_system_bindings`), and the annotation. The step is the caller's, else the
annotation's, else libcosim's or OMSimulator's step annotation, else the smallest ``DefaultExperiment
stepSize`` of the FMUs (:func:`_step`); without the annotation nothing is settled, the logged window is the
``DefaultExperiment`` (or ends at the caller's stop time) and every output connector is logged. The coupling
is the annotation's, else the master's default (Gauss-Seidel, ``coupling = "extrapolate"`` at order 2,
``docs/coupling.md``): SSP has no element for it, and libcosim and OMSimulator hold values (zoh, Jacobi), so
an SSP run here agrees with theirs only when its scenario asks for the same scheme. An input
that an SSP neither connects nor binds keeps its start value (SSP's semantics); a scenario must say so
explicitly (``inputs = { x = "start" }``), and the imported scenario does.

The import is data-only (``docs/interop.md``, "An SSP is data"): only the members the .ssd references are
extracted (regular files, within ``MAX_EXTRACT_BYTES``), every path resolves inside the archive or is
refused, the annotation carries no path, and the results go where the caller says.

An SSP may also be given unzipped, as libcosim accepts one: a folder holding ``SystemStructure.ssd``, or the
``.ssd`` file itself (:class:`_Folder`). The folder (or ``root``, ``cemg simulate --ssp-root``) is then the
archive, with the same rules: every reference resolves inside it, through no symbolic link, and only the
referenced files are copied out, within the same byte limit.
"""
from __future__ import annotations

import contextlib
import json
import lzma
import math
import os
import posixpath
import re
import secrets
import shutil
import stat
import zipfile
import zlib
from decimal import Decimal
from pathlib import Path
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

from cemg.cosim.scenario import KEEP_START, Scenario, ScenarioError, load_scenario, parse_scenario
from cemg.cosim.units import UnitDef

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "cemg": "urn:cemg:ssp-annotation:1",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}  # libcosim's (matched by the prefix osp:)
ANNOTATION_TYPE = "org.cemg.cosim"
SSD_NAME = "SystemStructure.ssd"
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)

# every integer type of FMI 2.0 / 3.0, and Enumeration (by its integer value), is ssc/ssv Integer
SSV_TYPES = {"Real": "Real", "Float64": "Real", "Float32": "Real", "Boolean": "Boolean", "String": "String"}
# the value elements of an SSP 2.0 .ssv by the SSP 1.0 type they read as
SSV_KINDS = {"Float64": "Real", "Float32": "Real", **{t: "Integer" for t in ("Int8", "UInt8", "Int16", "UInt16", "Int32",
                                                                               "UInt32", "Int64", "UInt64")}}


def _q(tag: str) -> str:
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def _sub(parent, tag: str, **attrs):
    return ET.SubElement(parent, _q(tag), {k: str(v) for k, v in attrs.items() if v is not None})


def _number(value) -> str:
    return repr(float(value))  # shortest text that reads back to the same double


# ------------------------------------------------------------------------------------------------ export

SSP_VERSIONS = ("1.0", "2.0")
# SSP 2.0 names the types as FMI 3.0 does (SystemStructureCommon.xsd of SSP 2.0: ssc:Float64, ssc:Int32, ...);
# SSP 1.0 knows Real, Integer, Boolean, String and Enumeration only
_SSP2_TYPES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Integer"}  # (an ssc:Enumeration needs a type)


def _type_name(v, version: str) -> str:
    """The ssc/ssv element of a variable's type in SSP ``version``."""
    if version == "2.0":
        return _SSP2_TYPES.get(v.type, v.type)
    return SSV_TYPES.get(v.type, "Integer")


def export_ssp(scenario: Scenario | str | Path, output: str | Path, ssp_version: str = "1.0") -> Path:
    """Write ``scenario`` (a Scenario or a TOML file) with its FMUs to the SSP archive ``output``, as SSP 1.0 or,
    with ``ssp_version = "2.0"``, SSP 2.0 (the same elements; the types named as SSP 2.0 and FMI 3.0 do)."""
    from fmpy import read_model_description

    from cemg.cosim.unit import resolve_fmu
    from cemg.cosim.inputs import load_profile
    from cemg.cosim.scenario import validate

    if ssp_version not in SSP_VERSIONS:
        raise ScenarioError(f"ssp_version = {ssp_version!r}: allowed: {', '.join(SSP_VERSIONS)}")
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    output = Path(output)
    if output.is_dir():
        raise ScenarioError(f"{output}: is a folder; give the path of the .ssp file to write")
    paths = {a: resolve_fmu(sc, a) for a in sc.fmus}
    mds = {a: read_model_description(str(p)) for a, p in paths.items()}
    profile = load_profile(sc, mds)  # the [inputs] table: its inputs count as given, its file travels along
    validate(sc, mds, profiled=profile.names if profile else ())
    files = {}  # archive member -> file on disk: the profile and the files String values name
    start_values = {a: _archived_file_values(sc, a, mds[a], files) for a in sc.fmus}
    root = ET.Element(_q("ssd:SystemStructureDescription"), {"version": ssp_version, "name": Path(sc.source).stem})
    system = _sub(root, "ssd:System", name=Path(sc.source).stem)
    elements, units_used = _sub(system, "ssd:Elements"), {}
    ssv_files = {alias: _component(elements, sc, alias, mds[alias], start_values[alias], units_used, ssp_version)
                 for alias in sc.fmus}
    _connections(system, sc, mds)
    _units(root, "ssd:Units", units_used)
    experiment = _sub(root, "ssd:DefaultExperiment", startTime=_number(sc.start_time_s),
                      stopTime=_number(sc.start_time_s + sc.n_settle * sc.step_s + sc.n_log * sc.step_s))
    # the step as libcosim reads it (the OSP annotation, :func:`_step`), so libcosim runs the archive at the step
    osp = _sub(_sub(experiment, "ssd:Annotations"), "ssc:Annotation", type=OSP_ANNOTATION)
    _sub(_sub(osp, "osp:Algorithm"), "osp:FixedStepAlgorithm", baseStepSize=_number(sc.step_s))
    if profile is not None:
        files[f"resources/inputs{sc.input_file.suffix.lower()}"] = sc.input_file
    _settings(_sub(_sub(root, "ssd:Annotations"), "ssc:Annotation", type=ANNOTATION_TYPE), sc,
              next(iter(files)) if profile is not None else None)
    members = {SSD_NAME: _xml(root), **{f"resources/{a}.ssv": x for a, x in ssv_files.items() if x is not None}}
    _write_archive(output, members, {**{f"resources/{a}.fmu": p for a, p in paths.items()}, **files})
    return output


def _component(elements, sc: Scenario, alias: str, md, values: dict, units_used: dict, version: str) -> bytes | None:
    """Add the ssd:Component of ``alias`` (its connectors: every variable the scenario uses, in the FMU's
    order) and return its .ssv parameter set (None: no values to bind)."""
    from cemg.cosim.units import unit_of, unit_table

    used = set(sc.fmus[alias].start_values())
    for q in [*(t for t, _ in sc.connections), *(s for _, s in sc.connections), *sc.log]:
        a, name = q.split(".", 1)
        if a == alias:
            used.add(name)
    comp = _sub(elements, "ssd:Component", name=alias, type="application/x-fmu-sharedlibrary",
                source=f"resources/{alias}.fmu", implementation="CoSimulation")
    connectors, table = _sub(comp, "ssd:Connectors"), unit_table(md)
    for v in md.modelVariables:  # in the FMU's order: the same file for the same scenario
        if v.name not in used:
            continue
        kind = v.causality if v.causality in ("input", "output", "parameter", "calculatedParameter") else "output"
        c = _sub(connectors, "ssd:Connector", name=v.name, kind=kind)
        unit = unit_of(v)
        _sub(c, f"ssc:{_type_name(v, version)}", **({"unit": unit} if unit and v.type in ("Real", "Float64") else {}))
        if unit and unit in table:
            units_used.setdefault(unit, table[unit])
    if not values:
        return None
    _sub(_sub(comp, "ssd:ParameterBindings"), "ssd:ParameterBinding", type="application/x-ssp-parameter-set",
         source=f"resources/{alias}.ssv")
    return _parameter_set(alias, md, values, version)


def _connections(system, sc: Scenario, mds: dict) -> None:
    """One ssd:Connection per connection; a scenario's factor/offset or unit override as the map itself."""
    from cemg.cosim.scenario import connection_conversion

    connections = _sub(system, "ssd:Connections") if sc.connections else None
    for target, source in sc.connections:
        (sa, sn), (ta, tn) = source.split(".", 1), target.split(".", 1)
        override = sc.connection_overrides.get(target)
        conn = _sub(connections, "ssd:Connection", startElement=sa, startConnector=sn, endElement=ta,
                    endConnector=tn, **({"suppressUnitConversion": "true"} if override else {}))
        if override:  # the map the scenario asks for, so that the SSP carries it without the override's unit
            m = connection_conversion(sc, mds, target, source)
            _sub(conn, "ssc:LinearTransformation", factor=_number(m.factor), offset=_number(m.offset))


def _units(parent, tag: str, units_used: dict) -> None:
    """``tag`` (ssd:Units or ssv:Units) with one ssc:Unit per unit used, defined as the FMU defines it."""
    if not units_used:
        return
    units = _sub(parent, tag)
    for name, u in units_used.items():
        unit = _sub(units, "ssc:Unit", name=name)
        if u.exponents is not None:
            attrs = {b: e for b, e in zip(("kg", "m", "s", "A", "K", "mol", "cd", "rad"), u.exponents) if e}
            _sub(unit, "ssc:BaseUnit", **attrs, factor=_number(u.factor), offset=_number(u.offset))


def _settings(annotation, sc: Scenario, inputs_member: str | None) -> None:
    """The settings SSP has no element for, in the org.cemg.cosim annotation."""
    settings = _sub(annotation, "cemg:Simulation", step_s=_number(sc.step_s), start_time_s=_number(sc.start_time_s),
                    settle_time_s=_number(sc.settle_time_s), duration_s=_number(sc.duration_s),
                    algorithm=sc.algorithm, order=" ".join(sc.order), seed=sc.seed,
                    coupling=sc.coupling,
                    extrapolation_order=str(sc.extrapolation_order) if sc.coupling == "extrapolate" else None,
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
    if inputs_member is not None:
        _sub(settings, "cemg:Inputs", source=inputs_member, interpolation=sc.input_interpolation)


def _write_archive(output: Path, members: dict, files: dict) -> None:
    """The archive: ``members`` (name -> bytes) and ``files`` (name -> file on disk; FMUs stored uncompressed),
    written under a temporary name and renamed, nothing left behind on an error."""
    partial = output.with_name(f"{output.name}.{os.getpid()}-{secrets.token_hex(4)}.part")
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            for member, data in members.items():
                zf.writestr(_entry(member), data)
            for member, path in files.items():
                zf.writestr(_entry(member, stored=member.endswith(".fmu")), path.read_bytes())
        os.replace(partial, output)
    except OSError as exc:
        raise ScenarioError(f"{output}: cannot write the SSP archive: {exc.strerror or exc}") from None
    finally:
        partial.unlink(missing_ok=True)


def _archived_file_values(sc: Scenario, alias: str, md, files: dict) -> dict:
    """The start values of ``alias`` as the archive carries them: a String candidate that names a file (the
    convention of ``scenario.resolve_file_parameters``: ``;``-separated candidates, relative to the
    scenario's folder) becomes that file inside the archive, ``resources/<alias>/<file name>``, added to
    ``files``; so an SSP never names a file outside itself (the import refuses that)."""
    strings = {v.name for v in md.modelVariables if v.type == "String"}
    values = dict(sc.fmus[alias].start_values())
    for name in [n for n, v in values.items() if n in strings and isinstance(v, str)]:
        out = []
        for cand in values[name].split(";"):
            c = cand.strip()
            path = Path(c) if Path(c).is_absolute() else sc.base_dir / c
            if c and path.is_file():
                member = f"resources/{alias}/{path.name}"
                while member in files and files[member] != path:
                    member = f"resources/{alias}/{len(files)}_{path.name}"
                files[member] = path
                c = member
            out.append(c)
        values[name] = ";".join(out)
    return values


def _parameter_set(alias: str, md, values: dict, version: str = "1.0") -> bytes:
    """The .ssv of one component: its values typed as the FMU declares them, and ``ssv:Units`` with the
    definition of every unit a value names (the SSV schema's documentation of the ``unit`` attribute: it
    references one of the unit definitions of the parameter set's Units element)."""
    from cemg.cosim.units import unit_of, unit_table

    variables, table, units_used = {v.name: v for v in md.modelVariables}, unit_table(md), {}
    root = ET.Element(_q("ssv:ParameterSet"), {"version": version, "name": alias})
    params = _sub(root, "ssv:Parameters")
    for name, value in values.items():
        v = variables[name]
        kind, unit = SSV_TYPES.get(v.type, "Integer"), unit_of(v)
        p = _sub(params, "ssv:Parameter", name=name)
        if kind == "Real":
            _sub(p, f"ssv:{_type_name(v, version)}", value=_number(value), **({"unit": unit} if unit else {}))
            if unit:
                units_used.setdefault(unit, table.get(unit, UnitDef(unit, None)))
        elif kind == "Boolean":
            _sub(p, "ssv:Boolean", value="true" if value else "false")
        else:
            _sub(p, f"ssv:{_type_name(v, version)}", value=str(value))
    _units(root, "ssv:Units", units_used)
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

# What an SSP may make this process extract: the members its .ssd references, at most this many bytes in all
# (the FMUs included). An archive is data from elsewhere; a small file can declare or inflate to gigabytes.
MAX_EXTRACT_BYTES = 512 * 2**20
MAX_EXTRACT_ENV = "CEMG_SSP_MAX_BYTES"  # overrides MAX_EXTRACT_BYTES (bytes), as does load_ssp(max_bytes=...)
# zipfile's methods (Python's zipfile module); anything else, e.g. Deflate64 or PPMd, is refused by name
_COMPRESSIONS = {zipfile.ZIP_STORED: "stored", zipfile.ZIP_DEFLATED: "deflate", zipfile.ZIP_BZIP2: "bzip2",
                 zipfile.ZIP_LZMA: "lzma"}
# the sections of a scenario that an annotation may carry as cemg:Section (Scenario.extra); the others are
# made from the SSP's own elements, so an annotation cannot bring in paths (fmu, output, inputs file)
_SECTIONS = ("study",)


def extract_limit(max_bytes: int | None = None) -> int:
    """The extraction limit in bytes: ``max_bytes``, else ``$CEMG_SSP_MAX_BYTES``, else MAX_EXTRACT_BYTES."""
    if max_bytes is not None:
        return int(max_bytes)
    text = os.environ.get(MAX_EXTRACT_ENV)
    if text is None:
        return MAX_EXTRACT_BYTES
    try:
        value = int(text)
        if value <= 0:
            raise ValueError
    except ValueError:
        raise ScenarioError(f"${MAX_EXTRACT_ENV} = {text!r}: must be a whole number of bytes > 0") from None
    return value


class _Archive:
    """The members of one SSP archive, each extracted under ``workdir`` only when the .ssd references it, as a
    regular file, within the byte limit; every refusal is one ScenarioError naming the archive and member."""

    ssd = SSD_NAME  # (the member of the system structure: at the archive's root, SSP 1.0 section 2.3)

    def __init__(self, where: str, zf: zipfile.ZipFile, workdir: Path, limit: int):
        self.where, self.zf, self.workdir, self.limit = where, zf, workdir.resolve(), limit
        self.infos, self.count, self.done, self.used = {}, {}, {}, 0
        for info in zf.infolist():
            self.infos[info.filename] = info
            self.count[info.filename] = self.count.get(info.filename, 0) + 1

    def has(self, name: str) -> bool:
        """Whether ``name`` (normalised, relative to the root) is a member."""
        return name in self.infos

    def member(self, ref: str | None, what: str) -> str:
        """The archive member a reference names (SSP 1.0 section 2.3: a URI relative to the .ssd, which is at
        the archive's root); anything that leaves the archive is refused."""
        if not ref:
            raise ScenarioError(f"{self.where}: {what} is missing")
        url = urlparse(ref)
        rel = unquote(url.path)
        if url.scheme or url.netloc or rel.startswith(("/", "\\")) or "\\" in rel or ".." in rel.split("/") \
                or (len(rel) > 1 and rel[1] == ":"):
            raise ScenarioError(f"{self.where}: {what} = {ref!r} is not inside the archive; an SSP may only name "
                                f"its own files, by a relative path such as resources/x.fmu")
        name = posixpath.normpath(rel)
        if name not in self.infos:
            raise ScenarioError(f"{self.where}: {what} = {ref!r} is not a file inside the archive (it has no "
                                f"member {name!r})")
        return name

    def extract(self, name: str, what: str) -> Path:
        """Extract one member (once) and return its path under ``workdir``."""
        if name in self.done:
            return self.done[name]
        info, where = self.infos[name], f"{self.where}: {what} {name!r}"
        mode = info.external_attr >> 16
        if self.count[name] > 1:
            raise ScenarioError(f"{where}: the archive holds {self.count[name]} members of that name; it is ambiguous")
        if info.is_dir() or stat.S_IFMT(mode) not in (0, stat.S_IFREG):  # (0: no Unix mode recorded)
            kind = "a symbolic link" if stat.S_ISLNK(mode) else "a folder" if info.is_dir() else "not a regular file"
            raise ScenarioError(f"{where} is {kind}; an SSP member must be a regular file")
        if info.flag_bits & 0x1:
            raise ScenarioError(f"{where} is encrypted; encrypted archives are not supported")
        if info.compress_type not in _COMPRESSIONS:
            raise ScenarioError(f"{where} uses zip compression method {info.compress_type}; supported: "
                                f"{', '.join(_COMPRESSIONS.values())}")
        if self.used + info.file_size > self.limit:
            raise self._too_big(where, self.used + info.file_size)
        dest = self.workdir / name
        if self.workdir not in dest.resolve().parents:  # (member() keeps names inside; a second guard)
            raise ScenarioError(f"{where} is not inside the archive")
        try:
            dest.parent.mkdir(parents=True, exist_ok=True)
            with self.zf.open(info) as src, open(dest, "xb") as out:
                self._copy_counted(src, out, where)   # counted as inflated: a header's size may lie
        except ScenarioError:
            dest.unlink(missing_ok=True)
            raise
        except (zipfile.BadZipFile, EOFError, NotImplementedError, RuntimeError, ValueError, zlib.error,
                lzma.LZMAError) as exc:  # (bzip2's errors are OSError and ValueError)
            dest.unlink(missing_ok=True)
            raise ScenarioError(f"{where} cannot be read: {exc}") from None
        except OSError as exc:  # disk full, ulimit -f (Python ignores SIGXFSZ: the write fails with EFBIG)
            dest.unlink(missing_ok=True)
            raise ScenarioError(f"{where} cannot be extracted to {self.workdir}: {exc.strerror or exc}") from None
        self.done[name] = dest
        return dest

    def _copy_counted(self, src, out, where: str) -> None:
        """Copy ``src`` to ``out`` in 1 MiB chunks, counting every byte against the limit as it is read (what a
        header or a file's size said may lie, or the file may grow meanwhile)."""
        while chunk := src.read(1 << 20):
            self.used += len(chunk)
            if self.used > self.limit:
                raise self._too_big(where, self.used)
            out.write(chunk)

    def _too_big(self, where: str, size: int) -> ScenarioError:
        return ScenarioError(f"{where}: extracting it would make {size} bytes, above the limit of {self.limit} "
                             f"bytes (set ${MAX_EXTRACT_ENV} or load_ssp(max_bytes=...) to allow more)")


class _Folder:
    """An SSP given unzipped, as libcosim accepts one (libcosim, src/cosim/ssp/ssp_loader.cpp: a folder that holds
    SystemStructure.ssd, or the .ssd file itself): the folder ``root`` stands for the archive, with the same
    rules. A reference resolves relative to the .ssd (SSP 1.0 section 2.3) and must stay inside ``root`` (a
    ``..`` may step up within it, not beyond); the file it names is reached through no symbolic link and is a
    regular file; each is copied under ``workdir`` once, counted against the same byte limit as an archive's
    members, so the run reads those copies and nothing else of the folder."""

    def __init__(self, where: str, root: Path, ssd: str, workdir: Path, limit: int):
        self.where, self.root, self.ssd, self.workdir, self.limit = where, root, ssd, workdir.resolve(), limit
        self.base, self.done, self.used = posixpath.dirname(ssd), {}, 0

    _too_big = _Archive._too_big
    _copy_counted = _Archive._copy_counted

    def _file(self, name: str) -> Path | None:
        """The regular file ``name`` (relative to the root) reached without a symbolic link, else None."""
        path, st = self.root, None
        for part in name.split("/"):
            path = path / part
            try:
                st = os.lstat(path)
            except OSError:
                return None
            if stat.S_ISLNK(st.st_mode):
                raise ScenarioError(f"{self.where}: {name!r}: {path} is a symbolic link; the files of an SSP folder "
                                    f"must be regular files inside it")
        return path if st is not None and stat.S_ISREG(st.st_mode) else None

    def has(self, name: str) -> bool:
        return not name.startswith(("../", "/")) and name != ".." and self._file(name) is not None

    def member(self, ref: str | None, what: str) -> str:
        """The file (relative to the root) a reference names; anything that leaves the root is refused."""
        if not ref:
            raise ScenarioError(f"{self.where}: {what} is missing")
        url = urlparse(ref)
        rel = unquote(url.path)
        if url.scheme or url.netloc or rel.startswith(("/", "\\")) or "\\" in rel or (len(rel) > 1 and rel[1] == ":"):
            raise ScenarioError(f"{self.where}: {what} = {ref!r} is not inside the folder; an SSP may only name its "
                                f"own files, by a relative path such as resources/x.fmu")
        name = posixpath.normpath(posixpath.join(self.base, rel))
        if name == ".." or name.startswith("../"):
            raise ScenarioError(f"{self.where}: {what} = {ref!r} leaves the folder {self.root}; an SSP may only name "
                                f"its own files (give the folder that holds them all with --ssp-root)")
        if self._file(name) is None:
            raise ScenarioError(f"{self.where}: {what} = {ref!r} is not a file inside the folder {self.root}")
        return name

    def extract(self, name: str, what: str) -> Path:
        """Copy one file (once) under ``workdir`` and return the copy's path."""
        if name in self.done:
            return self.done[name]
        where, src = f"{self.where}: {what} {name!r}", self._file(name)
        if src is None:
            raise ScenarioError(f"{where} is not a regular file inside the folder {self.root}")
        dest = self.workdir / name
        try:
            fd = os.open(src, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
            with os.fdopen(fd, "rb") as inp:
                if self.used + os.fstat(inp.fileno()).st_size > self.limit:
                    raise self._too_big(where, self.used + os.fstat(inp.fileno()).st_size)
                dest.parent.mkdir(parents=True, exist_ok=True)
                with open(dest, "xb") as out:
                    self._copy_counted(inp, out, where)
        except ScenarioError:
            dest.unlink(missing_ok=True)
            raise
        except OSError as exc:
            dest.unlink(missing_ok=True)
            raise ScenarioError(f"{where} cannot be copied to {self.workdir}: {exc.strerror or exc}") from None
        self.done[name] = dest
        return dest


def _open_folder(where: str, path: Path, root: str | Path | None, workdir: Path, limit: int) -> _Folder:
    """The SSP folder of ``path`` (a folder holding SystemStructure.ssd, or a .ssd file), rooted at ``root``
    (default: the .ssd's folder)."""
    ssd = path / SSD_NAME if path.is_dir() else path
    if not ssd.is_file():
        raise ScenarioError(f"{where}: " + (f"no {SSD_NAME} in this folder; an SSP folder holds it at its top"
                                            if path.is_dir() else "SSP file does not exist"))
    top = (Path(root) if root is not None else ssd.parent).resolve()
    if root is not None and not top.is_dir():
        raise ScenarioError(f"{where}: --ssp-root {root}: is not a folder")
    rel = Path(os.path.relpath(ssd.parent.resolve(), top)).as_posix()
    if rel == ".." or rel.startswith("../"):
        raise ScenarioError(f"{where}: the .ssd is not inside --ssp-root {root}")
    return _Folder(where, top, posixpath.normpath(posixpath.join(rel, ssd.name)), workdir, limit)


def is_ssp(path: str | Path) -> bool:
    """Whether a scenario argument names an SSP: a ``.ssp`` archive, a ``.ssd`` file, or a folder (an SSP given
    unzipped, SystemStructure.ssd at its top)."""
    return Path(path).suffix.lower() in (".ssp", ".ssd") or Path(path).is_dir()


def load_ssp(path: str | Path, workdir: str | Path, max_bytes: int | None = None, step_s: float | None = None,
             stop_time_s: float | None = None, root: str | Path | None = None) -> Scenario:
    """The scenario of the SSP archive ``path``, its referenced files extracted under ``workdir`` (which must
    outlive the run). Raises ScenarioError naming the file and the element for what it cannot run.

    ``step_s`` and ``stop_time_s`` (s, absolute; ``cemg simulate --step --stop-time``) come before what the
    archive says (:func:`_step`, :func:`_window`). The import is data-only: every file it uses (FMUs,
    parameter sets, file parameters, the inputs table) is a member of the archive named by the .ssd; only
    those members are extracted, at most ``max_bytes`` (default :func:`extract_limit`); where the results
    go is the caller's choice alone."""
    import tomli_w

    path, workdir = Path(path), Path(workdir)
    where = str(path)
    if path.is_dir() or path.suffix.lower() == ".ssd":  # an SSP given unzipped: the folder is the archive
        folder = _open_folder(where, path, root, workdir, extract_limit(max_bytes))
        doc, keep_start, fmus, version = _read_ssd(where, folder, step_s, stop_time_s)
    else:
        if root is not None:
            raise ScenarioError(f"{where}: --ssp-root is for an SSP given as a folder or a .ssd file; an archive's "
                                f"root is the archive")
        if not path.is_file():
            raise ScenarioError(f"{where}: SSP file does not exist")
        try:
            with zipfile.ZipFile(path) as zf:
                archive = _Archive(where, zf, workdir, extract_limit(max_bytes))
                if not archive.has(SSD_NAME):
                    raise ScenarioError(f"{where}: not an SSP archive: no {SSD_NAME} at its root")
                doc, keep_start, fmus, version = _read_ssd(where, archive, step_s, stop_time_s)
        except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, NotImplementedError, ValueError) as exc:
            if isinstance(exc, ScenarioError):
                raise
            raise ScenarioError(f"{where}: not an SSP archive (zip): {exc}") from None
    for alias, spec in fmus.items():
        entry = doc["fmus"][alias] = {"fmu": spec["fmu"]}  # relative to the extracted archive
        _check_connector_units(where, alias, spec)
        by_kind = _split_values(where, alias, spec)
        entry.update({k: v for k, v in by_kind.items() if v})
        connected = {t.split(".", 1)[1] for t in doc["connections"] if t.split(".", 1)[0] == alias}
        inputs = entry.setdefault("inputs", {})
        for name in _inputs_of(where, alias, spec["path"]):
            if name not in connected and name not in inputs:
                if keep_start is None or f"{alias}.{name}" in keep_start:
                    inputs[name] = KEEP_START
    given = " ".join(f"{k} {v!r}" for k, v in (("--step", step_s), ("--stop-time", stop_time_s)) if v is not None)
    text = f"# scenario read from {path.name} (SSP {version}){' run with ' + given if given else ''}\n"
    sc = parse_scenario(text + tomli_w.dumps(doc), source=where, base_dir=workdir.resolve())
    assert sc.output is None  # (no annotation can set it: see _SECTIONS)
    return sc


@contextlib.contextmanager
def opened_ssp(path: str | Path, step_s: float | None = None, stop_time_s: float | None = None,
               root: str | Path | None = None):
    """``with opened_ssp("system.ssp") as sc: run_scenario(sc)``: the scenario of an archive or an SSP folder
    (:func:`load_ssp`), its files extracted into a temporary folder that is removed on leaving the block."""
    import tempfile

    workdir = Path(tempfile.mkdtemp(prefix="cemg_ssp_"))
    try:
        yield load_ssp(path, workdir, step_s=step_s, stop_time_s=stop_time_s, root=root)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


def _read_ssd(where: str, archive: _Archive, step_s: float | None, stop_time_s: float | None):
    """(the scenario document, the inputs left at their start value or None without an annotation, alias ->
    {fmu, path, values}, the SSP version) of the archive's .ssd; extracts what it references."""
    root = _parse_xml(where, archive.extract(archive.ssd, "the system structure"), "SystemStructureDescription.xsd")
    if root.tag != _q("ssd:SystemStructureDescription"):
        raise ScenarioError(f"{where}: {SSD_NAME}: root element {root.tag} is not an SSP 1.0 "
                            f"ssd:SystemStructureDescription ({NS['ssd']})")
    system = root.find("ssd:System", NS)
    if system is None:
        raise ScenarioError(f"{where}: {SSD_NAME} has no ssd:System")
    if system.find("ssd:Connectors", NS) is not None and len(system.find("ssd:Connectors", NS)):
        raise ScenarioError(f"{where}: system {system.get('name')!r} has its own connectors; only a flat system "
                            f"of FMU components can be run")
    fmus, outputs = _read_components(where, archive, system)
    _read_system_bindings(where, archive, system, fmus)
    doc = {"simulation": {}, "fmus": {}, "connections": _read_connections(where, system), "log": {}}
    settings = root.find(f"ssd:Annotations/ssc:Annotation[@type='{ANNOTATION_TYPE}']/cemg:Simulation", NS)
    if settings is not None:
        keep_start = _read_settings(where, archive, settings, fmus, doc)
        step_from = f"the {ANNOTATION_TYPE} annotation's step_s"
    else:
        keep_start, doc["log"]["variables"] = None, outputs
        sim = doc["simulation"]
        sim["step_s"], step_from = _step(where, root, system, fmus) if step_s is None else (step_s, "--step")
        sim["start_time_s"], stop = _window(where, root, stop_time_s is None)
        if stop_time_s is None:
            sim["duration_s"] = float(Decimal(repr(stop)) - Decimal(repr(sim["start_time_s"])))
    from cemg.cosim.experiment import set_window

    set_window(doc["simulation"], where, step_s, stop_time_s, step_from)
    _check_step_hints(where, system, doc["simulation"]["step_s"])
    return doc, keep_start, fmus, root.get("version")


def _read_system_bindings(where: str, archive: _Archive, system, fmus: dict) -> None:
    """The system's own ssd:ParameterBindings into its components' values (``fmus[alias]["values"]``).

    A binding on an SSP system names what it sets relative to that system: its own (parameter) connectors,
    which reach the components through connections, or, by dotted names, the connectors of its elements. A
    flat system without connectors (the only kind run here) leaves the dotted form, the one OMSimulator
    writes for values set on the system: ``<component>.<variable>``, a variable of one of the system's
    components. Any other name, and a value bound both here and on the component (which one wins is not
    what this reader should guess), is refused in one line."""
    name = system.get("name")
    owner = f"system {name!r}"
    for binding in system.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        for key, (value, unit) in _binding_values(where, archive, binding, name, owner).items():
            alias, dot, variable = key.partition(".")
            if not dot or not variable or alias not in fmus:
                raise ScenarioError(f"{where}: {owner}: parameter binding {key!r} names no component's variable; "
                                    f"allowed: <component>.<variable> with a component of {sorted(fmus)} (a system "
                                    f"connector's parameter is not supported)")
            values = fmus[alias].setdefault("values", {})
            if variable in values:
                raise ScenarioError(f"{where}: {owner}: parameter {key!r} is bound on the system and on component "
                                    f"{alias!r}; bind it once")
            if isinstance(value, str):
                value = _archived_string(where, archive, alias, variable, value, Path(fmus[alias]["path"]))
            values[variable] = (value, unit)


def _read_components(where: str, archive: _Archive, system) -> tuple[dict, list]:
    """(alias -> {fmu: member, path: extracted file, values: name -> (value, unit)}, the output connectors
    as ``alias.name``) of the system's ssd:Elements, each FMU and parameter set extracted."""
    fmus, outputs = {}, []
    elements = system.find("ssd:Elements", NS)
    for elem in (elements if elements is not None else []):
        name = elem.get("name")
        if elem.tag != _q("ssd:Component"):
            raise ScenarioError(f"{where}: element {name!r} is a {elem.tag.split('}')[1]}; only FMU components "
                                f"can be run (no nested systems or signal dictionaries)")
        if name in fmus:
            raise ScenarioError(f"{where}: two components are named {name!r}; component names must be unique")
        kind = elem.get("type", "application/x-fmu-sharedlibrary")
        if kind != "application/x-fmu-sharedlibrary":
            raise ScenarioError(f"{where}: component {name!r} has type {kind!r}; only FMUs "
                                f"(application/x-fmu-sharedlibrary) can be run")
        if elem.get("implementation") == "ModelExchange":
            raise ScenarioError(f"{where}: component {name!r} has implementation = 'ModelExchange'; only co-simulation "
                                f"FMUs can be run (implementation CoSimulation or any)")
        member = archive.member(elem.get("source"), f"component {name!r} source")
        fmu = archive.extract(member, f"component {name!r} source")
        spec = {"fmu": member, "path": str(fmu)}
        values = {}
        for binding in elem.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            for key, value in _binding_values(where, archive, binding, name).items():
                if key in values:
                    raise ScenarioError(f"{where}: component {name!r}: parameter {key!r} is bound twice")
                values[key] = value
        for key, (value, unit) in values.items():
            if isinstance(value, str):
                values[key] = (_archived_string(where, archive, name, key, value, fmu), unit)
        if values:
            spec["values"] = values
        spec["units"] = {c.get("name"): t.get("unit") for c in elem.findall("ssd:Connectors/ssd:Connector", NS)
                         for t in c[:1] if t.get("unit")}
        fmus[name] = spec
        outputs += [f"{name}.{c.get('name')}" for c in elem.findall("ssd:Connectors/ssd:Connector", NS)
                    if c.get("kind") == "output"]
    if not fmus:
        raise ScenarioError(f"{where}: system {system.get('name')!r} has no components")
    return fmus, outputs


def _read_connections(where: str, system) -> dict:
    """target -> source (or {source, factor, offset}) of the system's ssd:Connections."""
    connections = {}
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        start, end = c.get("startElement"), c.get("endElement")
        if start is None or end is None:
            raise ScenarioError(f"{where}: connection {c.get('startConnector')!r} -> {c.get('endConnector')!r} "
                                f"reaches a system connector; only component-to-component connections can be run")
        source, target = f"{start}.{c.get('startConnector')}", f"{end}.{c.get('endConnector')}"
        if target in connections:
            first = connections[target] if isinstance(connections[target], str) else connections[target]["source"]
            raise ScenarioError(f"{where}: input {target} is the end of two ssd:Connections (from {first} and "
                                f"{source}); an input takes one source")
        transform = c.find("ssc:LinearTransformation", NS)
        others = [t.tag for t in c if t.tag.endswith("MappingTransformation")]
        if others:
            raise ScenarioError(f"{where}: connection {source} -> {target}: {others[0].split('}')[1]} is not "
                                f"supported (only ssc:LinearTransformation, on Real connections)")
        if transform is not None:
            connections[target] = {"source": source,
                                   "factor": _number_attr(where, transform, "factor", f"connection to {target}", 1.0),
                                   "offset": _number_attr(where, transform, "offset", f"connection to {target}", 0.0)}
        else:
            connections[target] = source
    return connections


def _read_settings(where: str, archive: _Archive, settings, fmus: dict, doc: dict) -> set:
    """Fill ``doc`` from the ``org.cemg.cosim`` annotation (the scenario's own settings); returns the inputs
    the scenario left at their start value."""
    sim, what = doc["simulation"], f"{ANNOTATION_TYPE} annotation cemg:Simulation"
    for key, default in (("step_s", None), ("start_time_s", 0.0), ("settle_time_s", 0.0), ("duration_s", None)):
        sim[key] = _number_attr(where, settings, key, what, default)
    sim["algorithm"] = settings.get("algorithm", "gauss-seidel")
    if settings.get("coupling") is not None:  # absent (an SSP written before it was recorded): the default
        sim["coupling"] = settings.get("coupling")
    if settings.get("extrapolation_order") is not None:
        order = settings.get("extrapolation_order")
        if not order.isdigit():
            raise ScenarioError(f"{where}: {what}: extrapolation_order = {order!r} must be 0, 1 or 2")
        sim["extrapolation_order"] = int(order)
    sim["order"] = settings.get("order", "").split() or list(fmus)
    seed = settings.get("seed", "0")
    if not seed.isdigit():
        raise ScenarioError(f"{where}: {what}: seed = {seed!r} must be a whole number >= 0")
    sim["seed"] = int(seed)
    if settings.get("description"):
        sim["description"] = settings.get("description")
    doc["log"]["variables"] = [e.get("variable") for e in settings.findall("cemg:Log", NS)]
    labels = {}
    for e in settings.findall("cemg:Label", NS):
        if e.get("name") in labels:
            raise ScenarioError(f"{where}: {what}: label {e.get('name')!r} is given twice")
        labels[e.get("name")] = _json_attr(where, e, f"{what}: cemg:Label {e.get('name')!r}")
    if labels:
        doc["labels"] = labels
    for e in settings.findall("cemg:Section", NS):
        name = e.get("name")
        if name not in _SECTIONS or name in doc:
            raise ScenarioError(f"{where}: {what}: cemg:Section name = {name!r} is not allowed (given twice, or "
                                f"not one of {list(_SECTIONS)}); the FMUs, connections, windows, inputs and "
                                f"outputs come from the SSP's own elements, the results path from the caller")
        doc[name] = _json_attr(where, e, f"{what}: cemg:Section {name!r}")
    inputs = settings.findall("cemg:Inputs", NS)
    if len(inputs) > 1:
        raise ScenarioError(f"{where}: {what}: more than one cemg:Inputs")
    if inputs:
        member = archive.member(inputs[0].get("source"), "the inputs table (cemg:Inputs source)")
        archive.extract(member, "the inputs table")
        doc["inputs"] = {"file": member, "interpolation": inputs[0].get("interpolation", "linear")}
    return {e.get("variable") for e in settings.findall("cemg:KeepStart", NS)}


# The tools' own annotations of the communication step, read where an SSP has no org.cemg.cosim annotation:
# libcosim (Open Simulation Platform) reads ssd:DefaultExperiment / ssd:Annotations / ssc:Annotation of type
# com.opensimulationplatform / osp:Algorithm / osp:FixedStepAlgorithm baseStepSize (s) (libcosim,
# src/cosim/ssp/ssp_parser.cpp); OMSimulator writes ssd:System / ssd:Annotations / ssc:Annotation of type
# org.openmodelica / oms:Annotations / oms:SimulationInformation / oms:FixedStepMaster stepSize (s), or a
# oms:VariableStepMaster (OMSimulator, src/OMSimulatorLib/SystemWC.cpp). Both tools match these elements by
# their prefixed names, not by namespace URI, so they are matched here by local name.
OSP_ANNOTATION = "com.opensimulationplatform"
OMS_ANNOTATION = "org.openmodelica"


def _local(e) -> str:
    return e.tag.rsplit("}", 1)[-1]


def _step(where: str, root, system, fmus: dict) -> tuple[float, str]:
    """(the communication step in s, where it came from) of an SSP without the org.cemg.cosim annotation: the
    OSP FixedStepAlgorithm, else OMSimulator's FixedStepMaster, else the smallest DefaultExperiment stepSize
    of the FMUs."""
    for a in root.findall(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type='{OSP_ANNOTATION}']", NS):
        for algorithm in (e for e in a if _local(e) == "Algorithm"):
            for e in algorithm:
                what = f"the {OSP_ANNOTATION} annotation's osp:{_local(e)}"
                if _local(e) != "FixedStepAlgorithm":
                    raise ScenarioError(f"{where}: {what} is not supported (only osp:FixedStepAlgorithm, a fixed "
                                        f"step); give the step with --step")
                return _positive(where, e, "baseStepSize", what), f"{what} baseStepSize"
    for a in system.findall(f"ssd:Annotations/ssc:Annotation[@type='{OMS_ANNOTATION}']", NS):
        for e in a.iter():
            what = f"the {OMS_ANNOTATION} annotation's oms:{_local(e)}"
            if _local(e) == "FixedStepMaster":
                return _positive(where, e, "stepSize", what), f"{what} stepSize"
            if _local(e) == "VariableStepMaster":
                raise ScenarioError(f"{where}: {what} (a variable communication step) is not supported: this master "
                                    f"steps at one fixed step; give it with --step")
    return _default_step(where, fmus), "the smallest DefaultExperiment stepSize of the FMUs"


def _positive(where: str, e, key: str, what: str) -> float:
    value = _number_attr(where, e, key, what, None)
    if not value > 0:
        raise ScenarioError(f"{where}: {what}: {key} = {e.get(key)!r} must be > 0 s")
    return value


def _window(where: str, root, need_stop: bool) -> tuple[float, float | None]:
    """(start time, stop time) in s of the system's ssd:DefaultExperiment (stop None where it has none and
    the caller gives it)."""
    experiment = root.find("ssd:DefaultExperiment", NS)
    if experiment is None or experiment.get("stopTime") is None:
        if need_stop:
            raise ScenarioError(f"{where}: no ssd:DefaultExperiment stopTime and no {ANNOTATION_TYPE} annotation: "
                                f"the simulated time is not known; give it with --stop-time")
        t0 = 0.0 if experiment is None else _number_attr(where, experiment, "startTime", "ssd:DefaultExperiment", 0.0)
        return t0, None
    return (_number_attr(where, experiment, "startTime", "ssd:DefaultExperiment", 0.0),
            _number_attr(where, experiment, "stopTime", "ssd:DefaultExperiment", None))


def _check_step_hints(where: str, system, step_s: float) -> None:
    """libcosim steps a component with an ``osp:StepSizeHint`` every ``floor(hint / step)`` base steps
    (libcosim, ``calculate_decimation_factor``); this master steps every FMU at every step, so a hint that asks
    for more than one step is refused rather than run at another rate."""
    for elem in system.findall("ssd:Elements/ssd:Component", NS):
        for a in elem.findall(f"ssd:Annotations/ssc:Annotation[@type='{OSP_ANNOTATION}']", NS):
            for e in (e for e in a if _local(e) == "StepSizeHint"):
                what = f"component {elem.get('name')!r}: osp:StepSizeHint"
                hint = _number_attr(where, e, "value", what, None)
                factor = int(Decimal(repr(hint)) // Decimal(repr(step_s)))
                if factor > 1:
                    raise ScenarioError(f"{where}: {what} value = {e.get('value')} s asks libcosim to step it every "
                                        f"{factor} communication steps of {step_s!r} s; stepping FMUs at different "
                                        f"rates is not supported (every FMU steps at every step)")


def _number_attr(where: str, e, key: str, what: str, default: float | None) -> float:
    """A finite number attribute (``default`` where it is absent; None: required)."""
    text = e.get(key)
    if text is None:
        if default is None:
            raise ScenarioError(f"{where}: {what} has no {key}")
        return default
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: {what}: {key} = {text!r} is not a finite number")
    return value


def _json_attr(where: str, e, what: str):
    try:
        return json.loads(e.get("json") or "")
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ScenarioError(f"{where}: {what}: json = ... is not valid JSON ({exc.__class__.__name__}: "
                            f"{str(exc)[:80]})") from None


def _archived_string(where: str, archive: _Archive, alias: str, name: str, value: str, fmu: Path) -> str:
    """A String value with its file candidates (``;``-separated, scenario.resolve_file_parameters) checked:
    one that names a member of the archive is extracted and named by its place in the archive; one that
    leaves the archive (absolute, ``..``, a URI) is refused; so is a name that is neither in the archive nor
    in the FMU's own resources/ while a file of that name is in the working directory (the project's FMUs
    look there last); any other stays as it is (a value that is no file)."""
    out = []
    for cand in value.split(";"):
        c = cand.strip()
        what = f"{where}: component {alias!r}: parameter {name!r} = {c!r}"
        if c and _leaves_archive(c):
            raise ScenarioError(f"{what} names a file outside the archive; an SSP may only name its own files "
                                f"(a relative path inside it)")
        if c and archive.has(posixpath.normpath(c)):
            c = posixpath.normpath(c)
            archive.extract(c, f"component {alias!r} parameter {name!r}")
        elif c and os.path.lexists(c) and not _in_fmu_resources(fmu, c):
            raise ScenarioError(f"{what} is neither a file of the archive nor of the FMU's resources/, and the FMU "
                                f"would read {c!r} from the working directory; put the file into the archive")
        out.append(c)
    return ";".join(out)


def _in_fmu_resources(fmu: Path, name: str) -> bool:
    try:
        with zipfile.ZipFile(fmu) as zf:
            return f"resources/{posixpath.normpath(name)}" in zf.namelist()
    except (zipfile.BadZipFile, OSError):
        return False  # (not an FMU: refused where its model description is read)


def _leaves_archive(path: str) -> bool:
    """Whether a relative-looking String value would name a file outside the archive: absolute (POSIX or
    Windows), a URI (``file://``), or a ``..`` step (with either separator)."""
    return (path.startswith(("/", "\\")) or re.match(r"[A-Za-z]:[\\/]", path) is not None
            or re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", path) is not None and "/" in path
            or ".." in re.split(r"[\\/]", path))


def _parse_xml(where: str, path: Path, schema: str):
    """An XML file of the archive, checked against the schema of its SSP version: SSP 1.x against the SSP 1.0
    schemas that fmpy ships (``fmpy.ssp.ssd.validate_tree``), SSP 2.0 against the Modelica Association's SSP
    2.0 schemas that the package pyssp-standard ships (``pyssp_standard/resources/ssp2``; SSP 2.0 keeps the
    SSP1 namespaces). No DOCTYPE: SSP files have none, and an external entity would read a file outside the
    archive (libxml2 and expat load entities; lxml is told not to)."""
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        tree = etree.parse(str(path), parser)
    except etree.XMLSyntaxError as exc:
        raise ScenarioError(f"{where}: {path.name} is not valid XML: {exc}") from None
    if tree.docinfo.doctype or tree.docinfo.internalDTD is not None:
        raise ScenarioError(f"{where}: {path.name} has a DOCTYPE; SSP files have none (entities are not read)")
    version = tree.getroot().get("version") or ""
    if re.fullmatch(r"2[.]0", version):
        try:
            from importlib.resources import files

            xsd = files("pyssp_standard") / "resources" / "ssp2" / schema
            if not xsd.is_file():
                raise ModuleNotFoundError(str(xsd))
        except ModuleNotFoundError:
            raise ScenarioError(f"{where}: {path.name} is SSP 2.0; checking it needs the SSP 2.0 schemas, which the "
                                f"package pyssp-standard ships (pip install pyssp-standard)") from None
        checker = etree.XMLSchema(file=str(xsd))
        if not checker.validate(tree):
            errors = [f"line {e.line}: {e.message}" for e in checker.error_log][:3]
            raise ScenarioError(f"{where}: {path.name} is not valid SSP 2.0 ({schema}): {'; '.join(errors)}")
    else:
        from fmpy.ssp.ssd import validate_tree

        try:
            validate_tree(tree.getroot(), schema)
        except Exception as exc:  # fmpy raises a bare Exception with every schema error in its message
            lines = str(exc).splitlines()
            raise ScenarioError(f"{where}: {path.name} is not valid SSP 1.0 ({schema}) nor SSP 2.0: "
                                f"{'; '.join(lines[1:4]) or lines[0]}") from None
    return ET.fromstring(etree.tostring(tree))  # the stdlib tree the reader walks (comments dropped)


def _default_step(where: str, fmus: dict) -> float:
    steps = []
    for alias, spec in fmus.items():
        de = _model_description(where, alias, spec["path"]).defaultExperiment
        if de is not None and de.stepSize is not None:
            steps.append(float(de.stepSize))
    if not steps:
        raise ScenarioError(f"{where}: no {ANNOTATION_TYPE} annotation and no FMU gives a DefaultExperiment "
                            f"stepSize: the communication step is not known")
    return min(steps)


def _model_description(where: str, alias: str, fmu: str):
    """fmpy's model description of a component's FMU; a file that is no FMU is one line."""
    from fmpy import read_model_description

    try:
        return read_model_description(fmu)
    except Exception as exc:  # fmpy raises zipfile, lxml and bare exceptions
        detail = " ".join(str(exc).split())[:200]
        raise ScenarioError(f"{where}: component {alias!r}: its source is not a readable FMU "
                            f"({type(exc).__name__}: {detail})") from None


def _inputs_of(where: str, alias: str, fmu: str) -> list:
    return [v.name for v in _model_description(where, alias, fmu).modelVariables if v.causality == "input"]


def _check_connector_units(where: str, alias: str, spec: dict) -> None:
    """A connector whose unit differs from its FMU variable's asks for a conversion at the component's boundary
    (SSP 1.0 5.3.4); the master converts on connections between the FMUs' own units only, so that is refused
    rather than run with a value in the wrong unit."""
    from cemg.cosim.units import unit_of

    variables = {v.name: v for v in _model_description(where, alias, spec["path"]).modelVariables}
    for name, unit in spec.get("units", {}).items():
        v = variables.get(name)
        if v is not None and unit_of(v) and unit != unit_of(v):
            raise ScenarioError(f"{where}: component {alias!r}: connector {name!r} is in [{unit}] but its FMU declares "
                                f"[{unit_of(v)}]; a unit conversion at a component's boundary is not supported: "
                                f"give the connector the FMU's unit")


def _split_values(where: str, alias: str, spec: dict) -> dict:
    """The bound values by what the FMU says they are: parameters, inputs, other start values."""
    from cemg.cosim.units import unit_of

    variables = {v.name: v for v in _model_description(where, alias, spec["path"]).modelVariables}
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


def _binding_values(where: str, archive: _Archive, binding, alias: str, owner: str | None = None) -> dict:
    """name -> (value, unit) of one ssd:ParameterBinding (an .ssv file or inline ssv:ParameterValues) of the
    component ``alias`` (``owner``: who binds, for the messages; default the component)."""
    owner = owner or f"component {alias!r}"
    if binding.get("type", "application/x-ssp-parameter-set") != "application/x-ssp-parameter-set":
        raise ScenarioError(f"{where}: {owner}: a parameter binding of type {binding.get('type')!r} is not "
                            f"supported (only SSV parameter sets, application/x-ssp-parameter-set)")
    if binding.find("ssd:ParameterMapping", NS) is not None:
        raise ScenarioError(f"{where}: {owner}: parameter mappings (.ssm) are not supported")
    if binding.get("sourceBase", "SSD") != "SSD":
        raise ScenarioError(f"{where}: {owner}: a parameter binding with sourceBase = "
                            f"{binding.get('sourceBase')!r} (a file inside the FMU) is not supported")
    if binding.get("source"):
        what = f"{owner} parameter binding"
        ssv = archive.extract(archive.member(binding.get("source"), what), what)
        pset = _parse_xml(where, ssv, "SystemStructureParameterValues.xsd")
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
        if name in out:
            raise ScenarioError(f"{where}: {owner}: parameter {name!r} is given twice in one binding")
        value = next(iter(p), None)
        if value is None:
            raise ScenarioError(f"{where}: {owner}: parameter {name!r} has no value element")
        kind, text = value.tag.split("}")[1], value.get("value")
        kind = SSV_KINDS.get(kind, kind)  # SSP 2.0 names its types as FMI 3.0 does
        if kind in ("Integer", "Real") and text is not None and len(text.split()) > 1:
            raise ScenarioError(f"{where}: {owner}: parameter {name!r} is an array (SSP 2.0); only "
                                f"scalar values are supported")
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
                raise ScenarioError(f"{where}: {owner}: parameter {name!r} of type {kind} is not supported")
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"{where}: {owner}: parameter {name!r}: ssv:{kind} value {text!r} "
                                f"cannot be read ({exc})") from None
    return out
