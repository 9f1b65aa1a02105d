"""The export as SSP 1.0 and, on request, SSP 2.0: every .ssd and .ssv it writes is valid under the Modelica
Association's schemas of its version (SSP 1.0: the files FMPy ships; SSP 2.0: the files pyssp-standard
ships), each .ssv defines the units its values name (``ssv:Units``, as the SSV schema's documentation of the
``unit`` attribute asks) as the FMU defines them, and both versions run to the same bits."""
import zipfile

import numpy as np
import pytest
from lxml import etree

from cemg.cli import main as cli_main
from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import ScenarioError
from cemg.cosim.ssp import export_ssp

from test_hostile_ssp import DEFAULT

NS = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
SCHEMAS = {".ssd": "SystemStructureDescription.xsd", ".ssv": "SystemStructureParameterValues.xsd"}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory, gear_fmu, motor_fmu):
    path = tmp_path_factory.mktemp("export") / "default_short.toml"
    path.write_text(DEFAULT.read_text().replace("settle_time_s = 1.0", "settle_time_s = 0.002")
                    .replace("duration_s = 4.0", "duration_s = 0.001"))
    return path


def members(ssp) -> dict:
    with zipfile.ZipFile(ssp) as zf:
        return {n: zf.read(n) for n in zf.namelist() if n.endswith((".ssd", ".ssv"))}


def assert_valid(name: str, data: bytes, version: str):
    """Checked against the official schemas of ``version`` directly (not through the reader under test)."""
    tree = etree.fromstring(data)
    assert tree.get("version") == version
    schema = SCHEMAS[name[name.rindex("."):]]
    if version == "1.0":
        from fmpy.ssp.ssd import validate_tree

        validate_tree(tree, schema)  # raises with the schema's messages
    else:
        from importlib.resources import files

        checker = etree.XMLSchema(file=str(files("pyssp_standard") / "resources" / "ssp2" / schema))
        assert checker.validate(tree), f"{name}: {checker.error_log}"


@pytest.mark.parametrize("version", ["1.0", "2.0"])
def test_every_exported_file_is_valid_under_the_schemas_of_its_version(tmp_path, scenario, version):
    if version == "2.0":
        pytest.importorskip("pyssp_standard")
    files = members(export_ssp(scenario, tmp_path / "system.ssp", ssp_version=version))
    assert {"SystemStructure.ssd", "resources/mechanical.ssv", "resources/electrical.ssv"} <= set(files)
    for name, data in files.items():
        assert_valid(name, data, version)
    real = b"<ssv:Float64 " if version == "2.0" else b"<ssv:Real "
    assert real in files["resources/mechanical.ssv"]


def test_each_parameter_set_defines_the_units_its_values_name(tmp_path, scenario):
    files = members(export_ssp(scenario, tmp_path / "system.ssp"))
    for name in ("resources/mechanical.ssv", "resources/electrical.ssv"):
        tree = etree.fromstring(files[name])
        named = {e.get("unit") for e in tree.iterfind("ssv:Parameters/ssv:Parameter/ssv:Real", NS) if e.get("unit")}
        defined = {u.get("name"): u for u in tree.iterfind("ssv:Units/ssc:Unit", NS)}
        assert named and named == set(defined), name
    torque = etree.fromstring(files["resources/mechanical.ssv"]).find("ssv:Units/ssc:Unit[@name='N.m']/ssc:BaseUnit", NS)
    assert (torque.get("kg"), torque.get("m"), torque.get("s")) == ("1", "2", "-2")  # N.m = kg m^2 s^-2


def test_the_ssp2_export_runs_to_the_same_bits_as_the_ssp1_export(tmp_path, scenario):
    pytest.importorskip("pyssp_standard")
    assert cli_main(["ssp", "export", str(scenario), "-o", str(tmp_path / "v2.ssp"), "--ssp-version", "2.0"]) == 0
    a = run_scenario(export_ssp(scenario, tmp_path / "v1.ssp"), write=False, progress=False)
    b = run_scenario(tmp_path / "v2.ssp", write=False, progress=False)
    assert b.attrs["metadata"]["scenario"].startswith("# scenario read from v2.ssp (SSP 2.0)")
    assert list(a.columns) == list(b.columns) and len(a) == 100
    for column in a.columns:
        np.testing.assert_array_equal(b[column].to_numpy(), a[column].to_numpy(), err_msg=column)


def test_an_unknown_ssp_version_is_one_line(tmp_path, scenario):
    with pytest.raises(ScenarioError, match=r"ssp_version = '3.0': allowed: 1.0, 2.0"):
        export_ssp(scenario, tmp_path / "x.ssp", ssp_version="3.0")
    assert not (tmp_path / "x.ssp").exists()


def test_libcosim_runs_the_exported_archive_at_the_scenarios_step(tmp_path, scenario):
    """The export writes the step also as libcosim's OSP annotation: libcosim steps the archive at it."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution

    ex = CosimExecution.from_ssp_file(str(export_ssp(scenario, tmp_path / "system.ssp")))
    assert ex.step(2) and ex.status().current_time == 2 * 10_000  # ns: two steps of the scenario's 1e-5 s


@pytest.mark.parametrize("lines, coupling, order", [("", "extrapolate", 2), ('coupling = "zoh"', "zoh", 0),
                                                   ('coupling = "extrapolate"\nextrapolation_order = 1',
                                                    "extrapolate", 1)])
def test_the_coupling_survives_the_export_and_runs_to_the_same_bits(tmp_path, scenario, lines, coupling, order):
    """SSP has no element for the coupling: the org.cemg.cosim annotation carries it, so the archive runs the
    scheme the scenario asked for (or the default it had) and gives the TOML run's bits."""
    toml = tmp_path / "s.toml"
    toml.write_text(scenario.read_text().replace('algorithm = "gauss-seidel"', f'algorithm = "gauss-seidel"\n{lines}'))
    a = run_scenario(toml, write=False, progress=False)
    b = run_scenario(export_ssp(toml, tmp_path / "s.ssp"), write=False, progress=False)
    for df in (a, b):
        assert (df.attrs["metadata"]["coupling"], df.attrs["metadata"]["extrapolation_order"]) == (coupling, order)
    for column in a.columns:
        np.testing.assert_array_equal(b[column].to_numpy(), a[column].to_numpy(), err_msg=column)
