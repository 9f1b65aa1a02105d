"""An SSP given unzipped (cemg.cosim.ssp): a folder holding SystemStructure.ssd, or the .ssd file itself, as
libcosim accepts one. The folder is the archive: every reference resolves inside it (or inside ``--ssp-root``),
with the same data-only rules as an archive, and the run equals the same scenario written as TOML.

The layout and the annotations are those of libcosim's own test SSP (libcosim, tests/data/ssp/demo/
SystemStructure.ssd: an OSP ``FixedStepAlgorithm baseStepSize`` in the DefaultExperiment, which has no start
or stop time; inline ``initialValues`` parameter sets; components whose ``source`` climbs to a sibling folder,
``../../fmi2/<name>.fmu``), with the project's two FMUs in place of libcosim's crane models."""
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from cemg.cli import main as cli_main
from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.results import read_results
from cemg.cosim.scenario import ScenarioError, parse_scenario
from cemg.cosim.ssp import load_ssp, opened_ssp

STEP_S = 2e-5  # the annotated baseStepSize: twice the FMUs' DefaultExperiment stepSize, so it decides
STOP_S = 0.004

# libcosim's demo SystemStructure.ssd, element for element, with the project's FMUs and connectors
DEMO_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription name="simple-cse-example" version="1.0"
                                xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
                                xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
                                xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
                                xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">

    <ssd:System name="cse-instance" description="The gearbox drive in the shape of libcosim's demo">

        <ssd:Elements>
            <ssd:Component name="mechanical" source="{fmus}GearPair.fmu">
                <ssd:Connectors>
                    <ssd:Connector name="T_e" kind="input"><ssc:Real/></ssd:Connector>
                    <ssd:Connector name="w_m" kind="output"><ssc:Real/></ssd:Connector>
                    <ssd:Connector name="y_p" kind="output"><ssc:Real/></ssd:Connector>
                    <ssd:Connector name="theta_p" kind="output"><ssc:Real/></ssd:Connector>
                </ssd:Connectors>
                <ssd:ParameterBindings>
                    <ssd:ParameterBinding>
                        <ssd:ParameterValues>
                            <ssv:ParameterSet version="1.0" name="initialValues">
                                <ssv:Parameters>
                                    <ssv:Parameter name="T_L">
                                        <ssv:Real value="2.825" />
                                    </ssv:Parameter>
                                    <ssv:Parameter name="w_m0">
                                        <ssv:Real value="156.71" />
                                    </ssv:Parameter>
                                </ssv:Parameters>
                            </ssv:ParameterSet>
                        </ssd:ParameterValues>
                    </ssd:ParameterBinding>
                </ssd:ParameterBindings>
            </ssd:Component>
            <ssd:Component name="electrical" source="{fmus}InductionMotor.fmu">
                <ssd:Connectors>
                    <ssd:Connector name="w_m" kind="input"><ssc:Real/></ssd:Connector>
                    <ssd:Connector name="T_e" kind="output"><ssc:Real/></ssd:Connector>
                    <ssd:Connector name="i_as" kind="output"><ssc:Real/></ssd:Connector>
                </ssd:Connectors>
                <ssd:ParameterBindings>
                    <ssd:ParameterBinding>
                        <ssd:ParameterValues>
                            <ssv:ParameterSet version="1.0" name="initialValues">
                                <ssv:Parameters>
                                    <ssv:Parameter name="V_ll">
                                        <ssv:Real value="400" />
                                    </ssv:Parameter>
                                    <ssv:Parameter name="P">
                                        <ssv:Integer value="4" />
                                    </ssv:Parameter>
                                </ssv:Parameters>
                            </ssv:ParameterSet>
                        </ssd:ParameterValues>
                    </ssd:ParameterBinding>
                </ssd:ParameterBindings>
            </ssd:Component>
        </ssd:Elements>

        <ssd:Connections>
            <ssd:Connection startElement="electrical" startConnector="T_e" endElement="mechanical" endConnector="T_e"/>
            <ssd:Connection startElement="mechanical" startConnector="w_m" endElement="electrical" endConnector="w_m"/>
        </ssd:Connections>

    </ssd:System>

    <ssd:DefaultExperiment>
        <ssd:Annotations>
            <ssc:Annotation type="com.opensimulationplatform">
                <osp:Algorithm>
                   <osp:FixedStepAlgorithm baseStepSize="{step}"/>
                </osp:Algorithm>
            </ssc:Annotation>
        </ssd:Annotations>
    </ssd:DefaultExperiment>

</ssd:SystemStructureDescription>
"""

EQUIVALENT = """
[simulation]
step_s = {step}
duration_s = {stop}
[fmus.mechanical]
fmu = "{gear}"
parameters = {{ T_L = 2.825, w_m0 = 156.71 }}
[fmus.electrical]
fmu = "{motor}"
parameters = {{ V_ll = 400.0, P = 4 }}
[connections]
"mechanical.T_e" = "electrical.T_e"
"electrical.w_m" = "mechanical.w_m"
[log]
variables = ["mechanical.w_m", "mechanical.y_p", "mechanical.theta_p", "electrical.T_e", "electrical.i_as"]
"""


def libcosim_tree(root: Path, gear_fmu, motor_fmu) -> Path:
    """libcosim's tests/data layout under ``root``: ssp/demo/SystemStructure.ssd, the FMUs in fmi2/; returns
    the .ssd's folder."""
    demo = root / "ssp" / "demo"
    demo.mkdir(parents=True)
    (root / "fmi2").mkdir()
    shutil.copy(gear_fmu, root / "fmi2" / "GearPair.fmu")
    shutil.copy(motor_fmu, root / "fmi2" / "InductionMotor.fmu")
    (demo / "SystemStructure.ssd").write_text(DEMO_SSD.format(fmus="../../fmi2/", step=STEP_S))
    return demo


def flat_folder(folder: Path, gear_fmu, motor_fmu) -> Path:
    """libcosim's demo.ssp unzipped: the .ssd next to the FMUs."""
    folder.mkdir(parents=True)
    shutil.copy(gear_fmu, folder / "GearPair.fmu")
    shutil.copy(motor_fmu, folder / "InductionMotor.fmu")
    (folder / "SystemStructure.ssd").write_text(DEMO_SSD.format(fmus="", step=STEP_S))
    return folder


def equivalent(gear_fmu, motor_fmu):
    return run_scenario(parse_scenario(EQUIVALENT.format(step=STEP_S, stop=STOP_S, gear=gear_fmu, motor=motor_fmu)),
                        write=False, progress=False)


def assert_same(df, ref):
    assert sorted(df.columns) == sorted(ref.columns) and len(df) == len(ref) == round(STOP_S / STEP_S)
    assert np.isfinite(ref["mechanical.y_p"]).all()
    for column in ref.columns:
        np.testing.assert_array_equal(df[column].to_numpy(), ref[column].to_numpy(), err_msg=column)


@pytest.fixture(scope="module")
def reference(gear_fmu, motor_fmu):
    return equivalent(gear_fmu, motor_fmu)


def test_libcosims_test_layout_runs_at_its_annotated_step_like_the_toml(tmp_path, gear_fmu, motor_fmu, reference,
                                                                        capsys):
    """``cemg simulate tests/data/ssp/demo --ssp-root tests/data``: the FMUs one folder up and across, inside the
    root given; the step is the OSP annotation's, the stop time the command line's (the demo gives none)."""
    demo = libcosim_tree(tmp_path / "data", gear_fmu, motor_fmu)
    out = tmp_path / "run.parquet"
    assert cli_main(["simulate", str(demo), "--ssp-root", str(tmp_path / "data"), "--stop-time", str(STOP_S),
                     "-o", str(out), "--no-progress", "--no-isolate"]) == 0
    df, meta = read_results(out)
    assert meta["step_s"] == STEP_S  # not the FMUs' DefaultExperiment stepSize of 1e-5 s
    assert meta["scenario"].startswith("# scenario read from demo (SSP 1.0) run with --stop-time")
    assert_same(df, reference)


@pytest.mark.parametrize("given", ["folder", "ssd"])
def test_an_unzipped_ssp_runs_from_its_folder_or_its_ssd_like_the_toml(tmp_path, gear_fmu, motor_fmu, reference,
                                                                      given):
    folder = flat_folder(tmp_path / "demo", gear_fmu, motor_fmu)
    path = folder if given == "folder" else folder / "SystemStructure.ssd"
    with opened_ssp(path, stop_time_s=STOP_S) as sc:
        assert sc.step_s == STEP_S
        assert_same(run_scenario(sc, write=False, progress=False), reference)
    assert sorted(p.name for p in folder.iterdir()) == ["GearPair.fmu", "InductionMotor.fmu", "SystemStructure.ssd"]


def test_libcosim_runs_the_same_folder_like_the_project_jacobi_run(tmp_path, gear_fmu, motor_fmu):
    """libcosim (libcosimpy) reads the same folder, at the same annotated step: its fixed-step algorithm is the
    project's Jacobi, and the two agree to round-off (as for the exported archive, tests/cosim/test_coupled.py)."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    folder = flat_folder(tmp_path / "demo", gear_fmu, motor_fmu)
    with opened_ssp(folder, stop_time_s=STOP_S) as sc:
        sc.algorithm, sc.coupling = "jacobi", "zoh"  # libcosim's scheme: Jacobi, each value held as received
        ours = run_scenario(sc, write=False, progress=False)
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(folder))
    assert ex.status().current_time == 0
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    n = round(STOP_S / STEP_S)
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(obs)
    refs = {}
    for q in ("mechanical.y_p", "mechanical.w_m", "electrical.T_e"):
        alias, name = q.split(".")
        refs[q] = (index[alias], next(v.reference for v in ex.slave_variables(index[alias]) if v.name.decode() == name))
        obs.start_time_series(*refs[q], CosimVariableType.REAL)
    assert ex.step(n) and ex.status().current_time == round(n * STEP_S * 1e9)  # ns: libcosim took the same step
    for q, (i, r) in refs.items():
        # libcosimpy returns one sample less than sample_count: steps 0 .. n - 1, the rows the master logs
        _, steps, values = obs.time_series_real_samples(i, r, from_step=0, sample_count=n + 1)
        m = len(values)
        assert list(steps) == list(range(m)) and m == len(ours) == n
        ref = ours[q].to_numpy()
        assert np.max(np.abs(np.asarray(values) - ref)) <= 1e-9 * np.max(np.abs(ref)), q


# ------------------------------------------------------------------------------- the folder is the archive

def refused(path, tmp_path, *words, **kw):
    """load_ssp refuses ``path`` with one line naming it and ``words`` (each call extracts into a folder of its own)."""
    with pytest.raises(ScenarioError) as info:
        load_ssp(path, tempfile.mkdtemp(prefix="work", dir=tmp_path), stop_time_s=STOP_S, **kw)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    for w in words:
        assert w in message, f"{w!r} not in {message!r}"
    return message


def test_a_reference_that_leaves_the_folder_is_refused(tmp_path, gear_fmu, motor_fmu):
    """Without --ssp-root the .ssd's folder is the archive: libcosim's ../../fmi2 leaves it."""
    demo = libcosim_tree(tmp_path / "data", gear_fmu, motor_fmu)
    refused(demo, tmp_path, "component 'mechanical' source = '../../fmi2/GearPair.fmu' leaves the folder",
            "--ssp-root")
    refused(demo, tmp_path, "leaves the folder", root=tmp_path / "data" / "ssp")  # a root too narrow
    (tmp_path / "elsewhere").mkdir()
    refused(demo, tmp_path, "not inside --ssp-root", root=tmp_path / "elsewhere")


@pytest.mark.parametrize("source,words", [
    ("{abs}", ["is not inside the folder", "relative path"]),
    ("file://{abs}", ["is not inside the folder"]),
    ("..\\GearPair.fmu", ["is not inside the folder"]),
    ("missing.fmu", ["is not a file inside the folder"]),
])
def test_what_an_archive_refuses_a_folder_refuses(tmp_path, gear_fmu, motor_fmu, source, words):
    folder = flat_folder(tmp_path / "demo", gear_fmu, motor_fmu)
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(ssd.read_text().replace('source="GearPair.fmu"', f'source="{source.format(abs=gear_fmu)}"'))
    refused(folder, tmp_path, *words)


def test_a_symbolic_link_in_the_folder_is_refused(tmp_path, gear_fmu, motor_fmu):
    """A link would read a file outside the folder while its name looks inside."""
    folder = flat_folder(tmp_path / "demo", gear_fmu, motor_fmu)
    (folder / "GearPair.fmu").unlink()
    os.symlink(gear_fmu, folder / "GearPair.fmu")
    refused(folder, tmp_path, "GearPair.fmu", "is a symbolic link")
    (folder / "sub").symlink_to(Path(gear_fmu).parent, target_is_directory=True)
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(ssd.read_text().replace('source="GearPair.fmu"', f'source="sub/{Path(gear_fmu).name}"'))
    refused(folder, tmp_path, "is a symbolic link")


def test_the_byte_limit_holds_for_a_folder(tmp_path, gear_fmu, motor_fmu):
    folder = flat_folder(tmp_path / "demo", gear_fmu, motor_fmu)
    limit = (folder / "SystemStructure.ssd").stat().st_size + 1000  # the .ssd fits, the first FMU does not
    refused(folder, tmp_path, "component 'mechanical' source 'GearPair.fmu'", f"above the limit of {limit} bytes",
            max_bytes=limit)
    assert not any(p.suffix == ".fmu" for p in tmp_path.glob("work*/**/*"))


def test_only_the_referenced_files_are_copied(tmp_path, gear_fmu, motor_fmu):
    folder = flat_folder(tmp_path / "demo", gear_fmu, motor_fmu)
    (folder / "secret.txt").write_text("not referenced")
    load_ssp(folder, tmp_path / "work", stop_time_s=STOP_S)
    copied = sorted(p.relative_to(tmp_path / "work").as_posix() for p in (tmp_path / "work").rglob("*") if p.is_file())
    assert copied == ["GearPair.fmu", "InductionMotor.fmu", "SystemStructure.ssd"]


def test_a_folder_without_a_system_structure_and_a_root_for_an_archive_are_one_line(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert cli_main(["simulate", str(tmp_path / "empty"), "--no-progress", "--no-isolate"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no SystemStructure.ssd in this folder" in err
    refused(tmp_path / "x.ssp", tmp_path, "--ssp-root is for an SSP given as a folder", root=tmp_path)
