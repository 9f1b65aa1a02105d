"""Write, with OMSimulator 3's own Python API, the SSP of the project's two FMUs that
tests/cosim/test_omsimulator_ssp.py runs, and keep its XML members in tests/fmus/omsimulator_ssp/.

    python tests/fmus/make_omsimulator_ssp.py --omsimulator PATH/TO/OMSimulator   # a git checkout

The system is the default scenario's (study/scenarios/default.toml): the GearPair FMU as ``mechanical`` with its
values set on the component (OMSimulator writes them inline), the InductionMotor FMU as ``electrical`` with its
values in an .ssv written by OMSimulator's ``SSV`` class and bound by ``addSSVReference``, the connections
``mechanical.T_e <- electrical.T_e`` and ``electrical.w_m <- mechanical.w_m``, and ``stopTime`` = STOP_S.
Every call is OMSimulator's (its test suite's pattern, testsuite/tests/api/setValueSSV2.py of OMSimulator):
``SSP(); addResource; addComponent; setValue; addSSVReference; addConnection; activeVariant.stopTime; export``.

OMSimulator's Python package cannot be imported without its native library: ``OMSimulator/__init__.py`` imports
``OMSimulator.capi``, whose last line ``Capi = capi()`` opens libOMSimulator with ``ctypes.CDLL``, and the
package reads ``Capi.getVersion()``; every other module imports ``OMSimulator`` first. No wheel of it exists
for Linux on PyPI (only the sdist, which downloads the library while it builds). The export itself makes one
native call, ``SSD.export``'s ``generationTool = capi.capi().getVersion()``. So the script opens the package
with a stand-in for the shared library (:class:`NoLibOMSimulator`) that answers ``oms_getVersion`` and raises
on any other call: the .ssd and .ssv are written by OMSimulator's Python code alone, the stand-in proves that
code calls nothing else native, and ``generationTool`` says where it came from. Nothing of OMSimulator is
kept in this repository (its licence is the OSMC-PL / AGPL); the FMUs are not kept either (the test packs
the members written here with the FMUs it builds, under the names OMSimulator gave them).
"""
from __future__ import annotations

import argparse
import ctypes
import subprocess
import sys
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

HERE = Path(__file__).parent
OUT = HERE / "omsimulator_ssp"  # the members kept: SystemStructure.ssd, resources/electrical.ssv
SOURCE_NOTE = OUT / "SOURCE"  # which OMSimulator sources wrote them
STOP_S = 0.004  # the DefaultExperiment stopTime, s: 400 steps of the FMUs' DefaultExperiment stepSize 1e-5 s
FMUS = {"mechanical": "GearPair", "electrical": "InductionMotor"}  # instance -> the project's FMU
INLINE = {"mechanical": {"T_L": 2.825, "w_m0": 156.71, "stiffness_table": "tvms_crack00.txt"}}  # default.toml
SSV_VALUES = {"electrical": {"V_ll": 400.0, "f_s": 50.0, "P": 4}}  # default.toml
CONNECTIONS = [("electrical", "T_e", "mechanical", "T_e"), ("mechanical", "w_m", "electrical", "w_m")]


class NoLibOMSimulator:
    """What ``ctypes.CDLL(libOMSimulator)`` returns here: ``oms_getVersion`` gives ``version``; every other
    function takes its ``argtypes``/``restype`` (as capi.py sets them) and raises when called."""

    def __init__(self, version: str):
        self._version = version.encode()

    def __getattr__(self, name: str):
        if name == "oms_getVersion":
            return _Function(name, lambda: self._version)
        return _Function(name, None)


class _Function:
    def __init__(self, name, body):
        self.name, self.body, self.argtypes, self.restype = name, body, None, None

    def __call__(self, *args):
        if self.body is None:
            raise RuntimeError(f"OMSimulator called native {self.name}, which the stand-in does not provide")
        return self.body(*args)


@contextmanager
def omsimulator(checkout: Path, version: str):
    """OMSimulator's Python package from its sources in ``checkout``, laid out as its CMake install lays it out
    (src/OMSimulatorPython/*.py and schema/{fmi2,fmi3,ssp} into lib/OMSimulator), opened and used with
    :class:`NoLibOMSimulator` for its shared library."""
    with tempfile.TemporaryDirectory() as tmp:
        package = Path(tmp) / "OMSimulator"
        (package / "schema").mkdir(parents=True)
        for py in (checkout / "src" / "OMSimulatorPython").glob("*.py"):
            (package / py.name).symlink_to(py.resolve())
        for folder in ("fmi2", "fmi3", "ssp"):
            (package / "schema" / folder).symlink_to((checkout / "schema" / folder).resolve(), target_is_directory=True)
        sys.path.insert(0, tmp)
        real_cdll = ctypes.CDLL

        def cdll(name, *args, **kwargs):
            return NoLibOMSimulator(version) if "OMSIMULATORLIB" in str(name) else real_cdll(name, *args, **kwargs)

        try:
            with mock.patch("ctypes.CDLL", cdll):
                import OMSimulator

                yield OMSimulator
        finally:
            sys.path.remove(tmp)


def source_commit(src: Path) -> tuple[str, str]:
    """(commit, ``git describe --tags``) of the OMSimulator checkout ``src``."""
    def git(*a):
        return subprocess.run(["git", "-C", str(src), *a], capture_output=True, text=True, check=True).stdout.strip()
    return git("rev-parse", "HEAD"), git("describe", "--tags")


def write_ssp(oms, fmus: dict, ssp: Path, work: Path) -> Path:
    """The SSP of ``fmus`` (instance -> FMU file), written by OMSimulator's API ``oms`` to ``ssp``."""
    CRef = oms.CRef
    model = oms.SSP(temp_dir=str(work / "oms-tmp"))
    for alias, fmu in fmus.items():
        model.addResource(str(fmu), new_name=f"resources/{alias}.fmu")
        model.addComponent(CRef("default", alias), f"resources/{alias}.fmu")
    for alias, values in INLINE.items():
        for name, value in values.items():
            model.setValue(CRef("default", alias, name), value)
    for alias, values in SSV_VALUES.items():
        ssv = oms.SSV()
        for name, value in values.items():
            ssv.setValue(name, value, oms.SignalType.Integer if isinstance(value, int) else oms.SignalType.Real)
        ssv.export(str(work / f"{alias}.ssv"))
        model.addResource(str(work / f"{alias}.ssv"), f"resources/{alias}.ssv")
        model.addSSVReference(CRef("default", alias), f"resources/{alias}.ssv")
    for start, start_connector, end, end_connector in CONNECTIONS:
        model.addConnection(CRef("default", start, start_connector), CRef("default", end, end_connector))
    model.activeVariant.stopTime = STOP_S
    model.export(str(ssp))
    return ssp


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--omsimulator", type=Path, required=True,
                   help="a git checkout of github.com/OpenModelica/OMSimulator (src/OMSimulatorPython and schema/ "
                        "are read)")
    args = p.parse_args(argv)
    from cemg.fmus.builder import ensure_fmu

    commit, describe = source_commit(args.omsimulator)
    version = f"OMSimulator {describe} Python API (libOMSimulator not loaded)"
    with tempfile.TemporaryDirectory() as tmp, omsimulator(args.omsimulator, version) as oms:
        ssp = write_ssp(oms, {a: ensure_fmu(n) for a, n in FMUS.items()}, Path(tmp) / "model.ssp", Path(tmp))
        with zipfile.ZipFile(ssp) as zf:
            names = zf.namelist()
            for name in names:
                if not name.endswith(".fmu"):
                    (OUT / name).parent.mkdir(parents=True, exist_ok=True)
                    (OUT / name).write_bytes(zf.read(name))
    SOURCE_NOTE.write_text(f"written by tests/fmus/make_omsimulator_ssp.py with OMSimulator's Python API\n"
                           f"OMSimulator {describe}, commit {commit} (github.com/OpenModelica/OMSimulator)\n"
                           f"members of the archive it exported, in its order: {' '.join(names)}\n")
    print(f"wrote {OUT} from OMSimulator {describe} ({commit}): {', '.join(names)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
