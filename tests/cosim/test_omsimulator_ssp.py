"""An SSP written by OMSimulator's own code, of the project's two FMUs, runs as it is through ``cemg simulate``,
to the same bits as the default scenario (study/scenarios/default.toml) written as TOML over the same window.

The archive's XML members, tests/fmus/omsimulator_ssp/SystemStructure.ssd and resources/electrical.ssv, were
written by OMSimulator 3's Python API (OMSimulator v3.0.0-167-g2940ef11, commit
2940ef11c2316c167bc78618d89de085b7cac52f of github.com/OpenModelica/OMSimulator; tests/fmus/omsimulator_ssp/SOURCE)
through tests/fmus/make_omsimulator_ssp.py: ``SSP(); addResource; addComponent; setValue; SSV().export;
addSSVReference; addConnection; activeVariant.stopTime; export``. OMSimulator's package opens its native library
when it is imported, and that library is not installable here (no Linux wheel on PyPI); the script gives it a
stand-in that answers only the version query (the ``generationTool`` string) and raises on any other native call,
so every element and attribute but that string is OMSimulator's Python code's. The test packs those members,
unchanged, with the FMUs it builds under the names OMSimulator gave them (resources/<instance>.fmu): an FMU is a
binary of this platform and of today's sources, not something to keep in the repository.
"""
import re
import tomllib
import zipfile
from pathlib import Path

import numpy as np
from lxml import etree

from cemg.cli import main as cli_main
from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.results import read_results
from cemg.cosim.scenario import parse_scenario

ROOT = Path(__file__).resolve().parents[2]
KEPT = ROOT / "tests" / "fmus" / "omsimulator_ssp"
DEFAULT = ROOT / "study" / "scenarios" / "default.toml"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
REGENERATE = "the kept SSP is stale: rerun tests/fmus/make_omsimulator_ssp.py --omsimulator <OMSimulator checkout>"


def connectors(kind: str) -> dict:
    """{component: [connector names of ``kind``, in the .ssd's order]} of the kept .ssd."""
    ssd = etree.parse(str(KEPT / "SystemStructure.ssd"))
    return {c.get("name"): [k.get("name") for k in c.iterfind("ssd:Connectors/ssd:Connector", NS) if k.get("kind") == kind]
            for c in ssd.iterfind("ssd:System/ssd:Elements/ssd:Component", NS)}


def omsimulator_archive(path: Path, fmus: dict) -> Path:
    """The kept members as they are, and ``fmus`` (instance -> FMU file) as resources/<instance>.fmu."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for member in ("SystemStructure.ssd", "resources/electrical.ssv"):
            zf.write(KEPT / member, member)
        for alias, fmu in fmus.items():
            zf.write(fmu, f"resources/{alias}.fmu")
    return path


def test_the_kept_ssp_declares_the_fmus_of_today(gear_fmu, motor_fmu):
    """OMSimulator writes a connector for every input, output, parameter and calculated parameter of an FMU;
    the kept .ssd must still list those of today's FMUs, or its run below tests an older interface."""
    from fmpy import read_model_description

    for alias, fmu in {"mechanical": gear_fmu, "electrical": motor_fmu}.items():
        variables = read_model_description(str(fmu)).modelVariables
        for kind in ("input", "output", "parameter", "calculatedParameter"):
            assert connectors(kind)[alias] == [v.name for v in variables if v.causality == kind], (alias, kind, REGENERATE)


def test_an_ssp_written_by_omsimulator_runs_as_it_is_like_the_default_toml(tmp_path, gear_fmu, motor_fmu):
    """No step annotation: the step is the FMUs' DefaultExperiment stepSize (1e-5 s, default.toml's step_s); the
    window is the DefaultExperiment's (0 to 4 ms, no settling); every output connector is logged; the values come
    inline (the gear) and from the .ssv (the motor). default.toml over that window and log, with its own coupling
    (Gauss-Seidel, mechanical first, the master's default extrapolation), gives the same bits."""
    ssp = omsimulator_archive(tmp_path / "model.ssp", {"mechanical": gear_fmu, "electrical": motor_fmu})
    out = tmp_path / "model.parquet"
    assert cli_main(["simulate", str(ssp), "-o", str(out), "--no-progress", "--no-isolate"]) == 0
    df, meta = read_results(out)

    stop_s = float(etree.parse(str(KEPT / "SystemStructure.ssd")).find("ssd:DefaultExperiment", NS).get("stopTime"))
    logged = [f"{alias}.{name}" for alias, names in connectors("output").items() for name in names]
    toml = DEFAULT.read_text()
    toml = re.sub(r"(?m)^settle_time_s = .*$", "settle_time_s = 0.0", toml)
    toml = re.sub(r"(?m)^duration_s = .*$", f"duration_s = {stop_s!r}", toml)
    toml = toml[:toml.index("[log]")] + "[log]\nvariables = [" + ", ".join(f'"{v}"' for v in logged) + "]\n"
    default = tomllib.loads(DEFAULT.read_text())["simulation"]
    ref = run_scenario(parse_scenario(toml), write=False, progress=False)
    ref_meta = ref.attrs["metadata"]

    assert meta["scenario"].startswith("# scenario read from model.ssp (SSP 2.0)")
    assert meta["step_s"] == default["step_s"] == ref_meta["step_s"]
    for key in ("algorithm", "order", "coupling", "extrapolation_order", "connections"):
        assert meta[key] == ref_meta[key], key
    assert meta["fmus"]["electrical"]["parameter_values"]["V_ll"] == 400.0  # from OMSimulator's .ssv
    assert meta["fmus"]["mechanical"]["parameter_values"]["T_L"] == 2.825  # inline on the component
    assert len(df) == len(ref) == round(stop_s / default["step_s"]) and list(df.columns) == list(ref.columns)
    assert np.isfinite(ref["mechanical.y_p"]).all() and ref["mechanical.y_p"].std() > 0
    for column in ref.columns:
        np.testing.assert_array_equal(df[column].to_numpy(), ref[column].to_numpy(), err_msg=column)
