"""SSP 2.0 archives (``version="2.0"`` with the SSP1 namespaces, as OMSimulator 3 writes them) are read and
checked against the Modelica Association's SSP 2.0 schemas, which the package pyssp-standard ships: the
same system as SSP 1.0 and as SSP 2.0 (FMI 3.0 type names in the .ssv) runs to the same bits; what breaks
the 2.0 schema, an array value, or a missing schema package is one line. An SSP in exactly the shape OMSimulator 3
exports one (no cemg annotation, no step annotation, OMSimulator's connectors, inline values and .ssv resource)
runs as it is, to the same bits as the same scenario written as TOML."""
import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import ScenarioError, parse_scenario
from cemg.cosim.ssp import load_ssp

from test_hostile_ssp import GEAR_SSV, SSD, export_short_default, pack, with_ssd


@pytest.fixture(scope="module")
def ssp1(tmp_path_factory, gear_fmu, motor_fmu):
    return export_short_default(tmp_path_factory.mktemp("ssp1"), duration_s=0.001)


def as_ssp2(ssp1) -> dict:
    """The members of ``ssp1`` as SSP 2.0: version 2.0 in the .ssd and the .ssv files, the gear's Real
    parameters as ssv:Float64 (SSP 2.0's name)."""
    with zipfile.ZipFile(ssp1) as zf:
        m = {i.filename: zf.read(i) for i in zf.infolist()}
    for name in [n for n in m if n.endswith((".ssd", ".ssv"))]:
        m = with_ssd(m, 'version="1.0"', 'version="2.0"', name)
    m[GEAR_SSV] = m[GEAR_SSV].replace(b"<ssv:Real ", b"<ssv:Float64 ")
    return m


def test_an_ssp2_archive_runs_like_the_ssp1_one(tmp_path, ssp1):
    pytest.importorskip("pyssp_standard")
    ssp2 = pack(tmp_path / "system2.ssp", as_ssp2(ssp1))
    assert b"<ssv:Float64 " in zipfile.ZipFile(ssp2).read(GEAR_SSV)
    a = run_scenario(ssp1, write=False, progress=False)
    b = run_scenario(ssp2, write=False, progress=False)
    assert b.attrs["metadata"]["scenario"].startswith("# scenario read from system2.ssp (SSP 2.0)")
    assert list(a.columns) == list(b.columns) and len(a) == 100
    for column in a.columns:
        np.testing.assert_array_equal(b[column].to_numpy(), a[column].to_numpy(), err_msg=column)


def test_an_ssp2_file_is_checked_against_the_ssp2_schema(tmp_path, ssp1):
    pytest.importorskip("pyssp_standard")
    m = with_ssd(as_ssp2(ssp1), 'kind="input"', 'kind="sideways"')
    with pytest.raises(ScenarioError, match=r"SystemStructure.ssd is not valid SSP 2.0 .*line \d+.*sideways"):
        load_ssp(pack(tmp_path / "bad.ssp", m), tmp_path / "w")


def test_an_array_value_is_refused(tmp_path, ssp1):
    pytest.importorskip("pyssp_standard")
    m = as_ssp2(ssp1)
    m = with_ssd(m, '<ssv:Float64 value="2.825"', '<ssv:Float64 value="2.825 3.0"', GEAR_SSV)
    with pytest.raises(ScenarioError, match="parameter 'T_L' is an array"):
        load_ssp(pack(tmp_path / "array.ssp", m), tmp_path / "w")


def test_without_the_schemas_an_ssp2_archive_is_one_line(tmp_path, ssp1, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyssp_standard", None)  # as if it were not installed
    with pytest.raises(ScenarioError, match=f"{SSD} is SSP 2.0; checking it needs .* pyssp-standard"):
        load_ssp(pack(tmp_path / "system2.ssp", as_ssp2(ssp1)), tmp_path / "w")


# ------------------------------------------------------------------------ an SSP as OMSimulator 3 writes it

# OMSimulator 3's Python API (OMSimulator, src/OMSimulatorPython: namespace.py, ssd.py SSD.export, system.py
# System.export, component.py Component.exportToSSD, connector.py, values.py Values.exportToSSD, unit.py, ssv.py
# SSV.export, fmu.py FMU.makeConnectors): the namespaces in this order, version "2.0", a connector for every
# input, output, parameter and calculated parameter of the FMU (kind = its causality, the type FMI names,
# the FMU's unit and description), values set on a component inline as a parameter set "parameters" that
# carries all the FMU's unit definitions, an .ssv resource (resources/<name>.ssv) bound by source, the
# FMUs as resources/<name>.fmu, every unit of the FMUs in ssd:Units, and a DefaultExperiment with its
# org.openmodelica result-file annotation and no communication step (OMSimulator 3 takes it from elsewhere)
OMS_NSMAP = {"ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
             "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
             "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
             "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
             "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
             "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
OMS_STOP_S = 0.004
OMS_INLINE = {"mechanical": {"T_L": 2.825, "w_m0": 156.71, "stiffness_table": "tvms_crack00.txt"}}
OMS_SSV = {"electrical": {"V_ll": 400.0, "f_s": 50.0, "P": 4}}
OMS_CONNECTIONS = [("electrical", "T_e", "mechanical", "T_e"), ("mechanical", "w_m", "electrical", "w_m")]


def _oms_variables(fmu):
    """(variables as OMSimulator's FMU class reads them: name, causality, type, unit, description; the unit
    definitions: name -> BaseUnit attributes as the modelDescription writes them) of an FMI 2.0 FMU."""
    from lxml import etree

    with zipfile.ZipFile(fmu) as zf:
        md = etree.fromstring(zf.read("modelDescription.xml"))
    units = {u.get("name"): dict(b.attrib) for u in md.iterfind("UnitDefinitions/Unit") for b in u.iterfind("BaseUnit")}
    out = []
    for v in md.iterfind("ModelVariables/ScalarVariable"):
        t = v[0]
        out.append((v.get("name"), v.get("causality", "local"), t.tag, t.get("unit"), v.get("description")))
    return out, units


def _oms_values(parent, values: dict, types: dict):
    """values.py add_parameters: one ssv:Parameter per value, typed as the connector is."""
    from lxml import etree

    e = etree.SubElement
    for name, value in values.items():
        p = e(parent, f"{{{OMS_NSMAP['ssv']}}}Parameter", name=name)
        text = ("true" if value else "false") if types[name] == "Boolean" else str(value)
        e(p, f"{{{OMS_NSMAP['ssv']}}}{types[name]}", value=text)


def omsimulator_ssp(path, fmus: dict) -> tuple:
    """The SSP OMSimulator 3 exports for ``SSP(); addResource(fmu, "resources/<alias>.fmu"); addComponent(...);
    setValue(...) (OMS_INLINE); addResource + addSSVReference (OMS_SSV); addConnection(...) (OMS_CONNECTIONS);
    setStopTime(OMS_STOP_S); export(path)``; returns (path, {alias: output connector names})."""
    from lxml import etree

    def q(tag):
        prefix, name = tag.split(":")
        return f"{{{OMS_NSMAP[prefix]}}}{name}"

    e = etree.SubElement
    root = etree.Element(q("ssd:SystemStructureDescription"), nsmap=OMS_NSMAP, name="model", version="2.0",
                         generationTool="OMSimulator v3.0.0", generationDateAndTime="2026-12-20T00:00:00.000000")
    system = e(root, q("ssd:System"), name="default")
    elements, all_units, outputs, members = e(system, q("ssd:Elements")), {}, {}, {}
    for alias, fmu in fmus.items():
        variables, units = _oms_variables(fmu)
        comp = e(elements, q("ssd:Component"), name=alias, type="application/x-fmu-sharedlibrary",
                 source=f"resources/{alias}.fmu", implementation="CoSimulation")
        connectors, types = e(comp, q("ssd:Connectors")), {}  # (component.py: if it has connectors)
        for name, causality, vtype, unit, description in variables:
            if causality not in ("input", "output", "parameter", "calculatedParameter"):
                continue
            c = e(connectors, q("ssd:Connector"), name=name, kind=causality)
            if description:
                c.set("description", description)
            t = e(c, q(f"ssc:{vtype}"))
            if unit is not None:
                t.set("unit", unit)
            types[name] = vtype
        assert len(connectors)
        outputs[alias] = [n for n, causality, *_ in variables if causality == "output"]
        if alias in OMS_INLINE:
            pset = e(e(e(e(comp, q("ssd:ParameterBindings")), q("ssd:ParameterBinding")), q("ssd:ParameterValues")),
                     q("ssv:ParameterSet"), version="2.0", name="parameters")
            _oms_values(e(pset, q("ssv:Parameters")), OMS_INLINE[alias], types)
            units_node = e(pset, q("ssv:Units"))
            for name, base in units.items():
                e(e(units_node, q("ssc:Unit"), name=name), q("ssc:BaseUnit"), **base)
        if alias in OMS_SSV:
            e(e(comp, q("ssd:ParameterBindings")), q("ssd:ParameterBinding"), source=f"resources/{alias}.ssv")
            ssv = etree.Element(q("ssv:ParameterSet"), nsmap={k: OMS_NSMAP[k] for k in ("ssc", "ssv")}, version="2.0",
                                name="parameters")
            _oms_values(e(ssv, q("ssv:Parameters")), OMS_SSV[alias], types)
            members[f"resources/{alias}.ssv"] = etree.tostring(ssv, encoding="utf-8", xml_declaration=True,
                                                               pretty_print=True)
        for name, base in units.items():
            all_units.setdefault(name, base)  # unique by name, the first FMU's definition (getUnitDefinitions)
        members[f"resources/{alias}.fmu"] = Path(fmu).read_bytes()
    connections = e(system, q("ssd:Connections"))
    for start, start_connector, end, end_connector in OMS_CONNECTIONS:
        e(connections, q("ssd:Connection"), startElement=start, startConnector=start_connector, endElement=end,
          endConnector=end_connector)
    if all_units:
        units_node = e(root, q("ssd:Units"))
        for name, base in all_units.items():
            e(e(units_node, q("ssc:Unit"), name=name), q("ssc:BaseUnit"), **base)
    experiment = e(root, q("ssd:DefaultExperiment"), startTime=str(0.0), stopTime=str(OMS_STOP_S))
    e(e(e(e(experiment, q("ssd:Annotations")), q("ssc:Annotation"), type="org.openmodelica"), q("oms:Annotations")),
      q("oms:SimulationInformation"), resultFile="model_res.mat", loggingInterval="0.0", bufferSize="10")
    members = {"SystemStructure.ssd": etree.tostring(root, encoding="utf-8", xml_declaration=True, pretty_print=True),
               **members}
    return pack(path, members), outputs


def test_an_ssp_written_by_omsimulator_runs_as_it_is_like_the_toml(tmp_path, gear_fmu, motor_fmu):
    """No cemg annotation and no step annotation: the step is the FMUs' DefaultExperiment stepSize, the window
    the DefaultExperiment, the logged variables every output connector, the unconnected inputs at their start
    values; the values come inline and from the .ssv. The same scenario as TOML gives the same bits."""
    pytest.importorskip("pyssp_standard")
    from fmpy import read_model_description

    fmus = {"mechanical": gear_fmu, "electrical": motor_fmu}
    ssp, outputs = omsimulator_ssp(tmp_path / "model.ssp", fmus)
    df = run_scenario(ssp, write=False, progress=False)
    meta = df.attrs["metadata"]
    assert meta["scenario"].startswith("# scenario read from model.ssp (SSP 2.0)")
    connected = {(end, c) for _, _, end, c in OMS_CONNECTIONS}
    keep = {a: [v.name for v in read_model_description(str(f)).modelVariables
                if v.causality == "input" and (a, v.name) not in connected] for a, f in fmus.items()}
    values = {a: {**OMS_INLINE.get(a, {}), **OMS_SSV.get(a, {})} for a in fmus}
    toml = "[simulation]\nstep_s = 1e-5\nduration_s = 0.004\n"
    for a, f in fmus.items():
        toml += f'[fmus.{a}]\nfmu = "{f}"\nparameters = {{ ' + ", ".join(
            f"{k} = {json.dumps(v)}" for k, v in values[a].items()) + " }\n"
        if keep[a]:
            toml += "inputs = { " + ", ".join(f'{n} = "start"' for n in keep[a]) + " }\n"
    toml += "[connections]\n" + "".join(f'"{e}.{ec}" = "{s}.{sc}"\n' for s, sc, e, ec in OMS_CONNECTIONS)
    toml += "[log]\nvariables = " + json.dumps([f"{a}.{n}" for a in fmus for n in outputs[a]]) + "\n"
    ref = run_scenario(parse_scenario(toml), write=False, progress=False)
    assert meta["step_s"] == 1e-5 and len(df) == len(ref) == 400
    assert list(df.columns) == list(ref.columns)
    assert np.isfinite(ref["mechanical.y_p"]).all()
    for column in ref.columns:
        np.testing.assert_array_equal(df[column].to_numpy(), ref[column].to_numpy(), err_msg=column)
    assert meta["fmus"]["electrical"]["parameter_values"]["V_ll"] == 400.0  # from the .ssv


def test_a_parameter_binding_of_the_system_itself_is_one_line(tmp_path, gear_fmu, motor_fmu):
    """A binding on the system whose names are the component's own (``V_ll``, not ``electrical.V_ll``) names no
    component's variable: refused rather than dropped (the dotted form runs: test_ssp_system_bindings.py)."""
    pytest.importorskip("pyssp_standard")
    ssp, _ = omsimulator_ssp(tmp_path / "model.ssp", {"mechanical": gear_fmu, "electrical": motor_fmu})
    with zipfile.ZipFile(ssp) as zf:
        m = {i.filename: zf.read(i) for i in zf.infolist()}
    m = with_ssd(m, '<ssd:System name="default">', '<ssd:System name="default"><ssd:ParameterBindings>'
                 '<ssd:ParameterBinding source="resources/electrical.ssv"/></ssd:ParameterBindings>')
    with pytest.raises(ScenarioError, match="system 'default': parameter binding 'V_ll' names no component's variable"):
        load_ssp(pack(tmp_path / "bad.ssp", m), tmp_path / "w")
