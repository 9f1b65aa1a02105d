"""Hostile SSP archives (cemg.cosim.ssp): each one is the exact reproduction of a tester's finding, built in
tmp_path with zipfile from an archive the project exported. Every one is refused by one line naming the
archive and the element (``cemg simulate`` exits 2, no traceback), nothing is read or written outside the
archive and the folders the caller chose, and no member the .ssd does not reference is extracted."""
import os
import resource
import stat
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cemg.cli import main as cli_main
from cemg.cosim.scenario import ScenarioError
from cemg.cosim.ssp import MAX_EXTRACT_ENV, export_ssp, load_ssp

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "study" / "scenarios" / "default.toml"
SSD = "SystemStructure.ssd"
GEAR_SSV = "resources/mechanical.ssv"
LOG = '<cemg:Log variable="mechanical.y_p" />'


def export_short_default(d: Path, duration_s: float = 0.005) -> Path:
    """The default scenario with short windows (2 ms settling, ``duration_s`` logged) exported as ``d/system.ssp``
    (the SSP tests of tests/cosim share it)."""
    scenario = d / "default_short.toml"
    scenario.write_text(DEFAULT.read_text().replace("settle_time_s = 1.0", "settle_time_s = 0.002")
                        .replace("duration_s = 4.0", f"duration_s = {duration_s:g}"))
    return export_ssp(scenario, d / "system.ssp")


def members_of(ssp: Path) -> dict:
    """name -> bytes of an SSP archive's members."""
    with zipfile.ZipFile(ssp) as zf:
        return {i.filename: zf.read(i) for i in zf.infolist()}


@pytest.fixture(scope="module")
def members(tmp_path_factory, gear_fmu, motor_fmu):
    """name -> bytes of the default scenario (short windows) exported as an SSP."""
    return members_of(export_short_default(tmp_path_factory.mktemp("exported")))


def pack(path: Path, members: dict, infos: dict | None = None) -> Path:
    """An archive of ``members`` (name -> bytes); ``infos``: name -> ZipInfo to write that member with."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr((infos or {}).get(name, name), data)
    return path


def with_ssd(members: dict, old: str, new: str, name: str = SSD) -> dict:
    text = members[name].decode()
    assert old in text
    return {**members, name: text.replace(old, new, 1).encode()}


def refused(ssp: Path, tmp_path: Path, capsys, *words) -> str:
    """``cemg simulate ssp``: exit 2, one line on stderr naming the archive and ``words``, no results file."""
    out = tmp_path / "results" / "run.parquet"
    assert cli_main(["simulate", str(ssp), "-o", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    assert str(ssp) in err
    for w in words:
        assert w in err, f"{w!r} not in {err!r}"
    assert not out.exists()
    return err


def extracted(workdir: Path) -> set:
    return {p.relative_to(workdir).as_posix() for p in workdir.rglob("*") if p.is_file()}


# ---------------------------------------------------------------------------- 1. paths leave the archive

def test_an_annotation_section_cannot_name_an_fmu_outside_the_archive(tmp_path, capsys, members, gear_fmu):
    """<cemg:Section name="fmus"> would replace the components by a native library from anywhere."""
    m = with_ssd(members, LOG, f'<cemg:Section name="fmus" json=\'{{"x": {{"fmu": "{gear_fmu}"}}}}\'/>{LOG}')
    refused(pack(tmp_path / "a.ssp", m), tmp_path, capsys, "cemg:Section name = 'fmus' is not allowed")


@pytest.mark.parametrize("where", ["absolute", "temporary"])
def test_an_annotation_cannot_choose_where_results_go(tmp_path, capsys, members, where):
    """A [simulation] section with output: an absolute path anywhere, or a relative one, which would land in
    the import's temporary folder and be deleted with it. The location is the command line's alone."""
    elsewhere = tmp_path / "elsewhere" / "stolen.parquet"
    output = str(elsewhere) if where == "absolute" else "results/lost.parquet"
    section = f'<cemg:Section name="simulation" json=\'{{"step_s": 1e-05, "duration_s": 1e-4, "output": "{output}"}}\'/>'
    refused(pack(tmp_path / "b.ssp", with_ssd(members, LOG, section + LOG)), tmp_path, capsys,
            "'simulation' is not allowed", "results path from the caller")
    assert not elsewhere.exists()


def test_an_annotation_cannot_read_an_inputs_file_outside_the_archive(tmp_path, capsys, members):
    secret = tmp_path / "secret.csv"
    secret.write_text("time,electrical.w_m\n0,1\n")
    section = f'<cemg:Section name="inputs" json=\'{{"file": "{secret}"}}\'/>'
    err = refused(pack(tmp_path / "c.ssp", with_ssd(members, LOG, section + LOG)), tmp_path, capsys,
                  "'inputs' is not allowed")
    assert "electrical.w_m" not in err


@pytest.mark.parametrize("value", ["/etc/passwd", "../../../../etc/hostname", "file:///etc/passwd",
                                   "tvms_crack00.txt;/etc/passwd"])
def test_a_file_parameter_outside_the_archive_is_refused_unread(tmp_path, capsys, members, value):
    """stiffness_table in the .ssv names a file outside the archive: refused before any FMU opens it, and
    the message quotes the value, never the file's content."""
    m = with_ssd(members, '<ssv:String value="tvms_crack00.txt" />', f'<ssv:String value="{value}" />', GEAR_SSV)
    err = refused(pack(tmp_path / "d.ssp", m), tmp_path, capsys, "'stiffness_table'", "outside the archive")
    assert "root:" not in err and os.uname().nodename not in err.replace(str(tmp_path), "")


def test_a_file_parameter_inside_the_archive_is_extracted_and_used(tmp_path, members):
    """The other side of the rule: a table the archive carries is what the FMU reads."""
    table = (ROOT / "fmu" / "GearPair" / "resources" / "tvms_crack00.txt").read_bytes()
    m = with_ssd(members, '<ssv:String value="tvms_crack00.txt" />',
                 '<ssv:String value="resources/tables/mine.txt" />', GEAR_SSV)
    sc = load_ssp(pack(tmp_path / "e.ssp", {**m, "resources/tables/mine.txt": table}), tmp_path / "w")
    assert sc.fmus["mechanical"].parameters["stiffness_table"] == "resources/tables/mine.txt"
    assert (tmp_path / "w" / "resources" / "tables" / "mine.txt").read_bytes() == table


@pytest.mark.parametrize("source", ["/abs/GearPair.fmu", "../GearPair.fmu", "file:///abs/GearPair.fmu",
                                    "resources/../../GearPair.fmu"])
def test_a_component_source_outside_the_archive_is_refused(tmp_path, members, source):
    m = with_ssd(members, 'source="resources/mechanical.fmu"', f'source="{source}"')
    with pytest.raises(ScenarioError, match="component 'mechanical' source .* is not inside the archive"):
        load_ssp(pack(tmp_path / "f.ssp", m), tmp_path / "w")


@pytest.mark.parametrize("used,words", [(True, ["mechanical.ssv", "external entity"]), (False, ["DOCTYPE"])])
def test_an_external_entity_is_not_read(tmp_path, capsys, members, used, words):
    """An XXE in the .ssv (an entity that would read /etc/passwd into a value): refused by libxml2 where it
    is used, by the import where it is only declared (SSP files have no DOCTYPE); the file is never read."""
    text = members[GEAR_SSV].decode().replace(
        "<?xml version='1.0' encoding='UTF-8'?>",
        "<?xml version='1.0' encoding='UTF-8'?>\n<!DOCTYPE x [<!ENTITY e SYSTEM \"file:///etc/passwd\">]>")
    if used:
        text = text.replace('value="tvms_crack00.txt"', 'value="&e;"')
    err = refused(pack(tmp_path / "g.ssp", {**members, GEAR_SSV: text.encode()}), tmp_path, capsys, *words)
    assert "root:" not in err


# ---------------------------------------------------------------------------- 2. duplicates

def test_two_connections_into_one_input_are_an_error(tmp_path, capsys, members):
    extra = ('<ssd:Connection startElement="electrical" startConnector="T_e" endElement="mechanical" '
             'endConnector="T_e" />')
    text = members[SSD].decode()
    i = text.index("<ssd:Connection ")
    m = {**members, SSD: (text[:i] + extra + text[i:]).encode()}
    refused(pack(tmp_path / "h.ssp", m), tmp_path, capsys, "input mechanical.T_e is the end of two ssd:Connections")


def test_two_components_with_one_name_are_an_error(tmp_path, capsys, members):
    m = with_ssd(members, '<ssd:Component name="electrical"', '<ssd:Component name="mechanical"')
    m = with_ssd(m, 'endElement="electrical"', 'endElement="mechanical"')
    refused(pack(tmp_path / "i.ssp", m), tmp_path, capsys, "two components are named 'mechanical'")


# ---------------------------------------------------------------------------- 3. what is extracted

def test_only_referenced_members_are_extracted(tmp_path, members):
    """A member the .ssd does not reference (the tester's was 4 GiB and took 80 s) is never inflated."""
    ssp = pack(tmp_path / "j.ssp", {**members, "resources/huge.bin": bytes(64 * 2**20)})
    load_ssp(ssp, tmp_path / "w")
    assert extracted(tmp_path / "w") == {SSD, GEAR_SSV, "resources/electrical.ssv", "resources/mechanical.fmu",
                                         "resources/electrical.fmu"}


def test_the_extraction_limit_is_stated_and_overridable(tmp_path, members, monkeypatch):
    ssp = pack(tmp_path / "k.ssp", members)
    with pytest.raises(ScenarioError, match=f"above the limit of 100000 bytes .*{MAX_EXTRACT_ENV}"):
        load_ssp(ssp, tmp_path / "w1", max_bytes=100_000)
    monkeypatch.setenv(MAX_EXTRACT_ENV, "100000")
    with pytest.raises(ScenarioError, match="above the limit of 100000 bytes"):
        load_ssp(ssp, tmp_path / "w2")
    monkeypatch.setenv(MAX_EXTRACT_ENV, str(10 * 2**20))
    assert set(load_ssp(ssp, tmp_path / "w3").fmus) == {"mechanical", "electrical"}
    monkeypatch.setenv(MAX_EXTRACT_ENV, "lots")
    with pytest.raises(ScenarioError, match=f"{MAX_EXTRACT_ENV} = 'lots'"):
        load_ssp(ssp, tmp_path / "w4")


def _patch(ssp: Path, name: str, local_at: int, central_at: int, fmt: str, value: int) -> None:
    """Overwrite one field of member ``name`` in its local header and its central directory entry (APPNOTE.TXT
    4.3.7 and 4.3.12: field offsets within each; a None offset leaves that header as it is)."""
    raw = bytearray(ssp.read_bytes())
    with zipfile.ZipFile(ssp) as zf:
        local = zf.getinfo(name).header_offset
    eocd = raw.rindex(b"PK\x05\x06")
    at = struct.unpack_from("<I", raw, eocd + 16)[0]  # start of the central directory
    while True:
        n, extra, comment = struct.unpack_from("<HHH", raw, at + 28)
        if raw[at + 46:at + 46 + n].decode() == name:
            break
        at += 46 + n + extra + comment
    if local_at is not None:
        struct.pack_into(fmt, raw, local + local_at, value)
    struct.pack_into(fmt, raw, at + central_at, value)
    ssp.write_bytes(bytes(raw))


def test_a_member_that_inflates_past_its_declared_size_is_stopped(tmp_path, members):
    """The size in the zip header is the archive's word; what inflates is what is counted."""
    ssp = pack(tmp_path / "l.ssp", {**members, GEAR_SSV: members[GEAR_SSV] + b" " * 3_000_000})
    _patch(ssp, GEAR_SSV, None, 24, "<I", 1000)  # the central directory says 1 kB uncompressed
    with pytest.raises(ScenarioError, match=f"{GEAR_SSV}'"):
        load_ssp(ssp, tmp_path / "w", max_bytes=2_000_000 + len(b"".join(members.values())))
    assert not (tmp_path / "w" / GEAR_SSV).exists()


def test_encrypted_unknown_compression_and_symlink_members_are_refused(tmp_path, capsys, members):
    link = zipfile.ZipInfo(GEAR_SSV)
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    refused(pack(tmp_path / "m.ssp", {**members, GEAR_SSV: b"/etc/passwd"}, {GEAR_SSV: link}), tmp_path, capsys,
            "is a symbolic link")
    ssp = pack(tmp_path / "n.ssp", members)
    _patch(ssp, GEAR_SSV, 6, 8, "<H", 0x1)  # general purpose flag bit 0: encrypted
    refused(ssp, tmp_path, capsys, "is encrypted")
    ssp = pack(tmp_path / "o.ssp", members)
    _patch(ssp, GEAR_SSV, 8, 10, "<H", 9)  # method 9, Deflate64, which Python's zipfile does not read
    refused(ssp, tmp_path, capsys, "zip compression method 9")


def test_extraction_under_a_file_size_limit_is_one_line(tmp_path, members):
    """``ulimit -f`` smaller than the FMU: the extraction fails with one line, no OSError traceback."""
    ssp = pack(tmp_path / "p.ssp", members)
    limit = 1_000_000  # bytes; the gear FMU is 1.8 MB

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    run = subprocess.run([sys.executable, "-m", "cemg.cli", "simulate", str(ssp), "-o", str(tmp_path / "r.parquet"),
                          "--no-progress"], capture_output=True, text=True, preexec_fn=small_files, timeout=120,
                         env={**os.environ, "TMPDIR": str(tmp_path)})
    assert run.returncode == 2, run.stderr
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr, run.stderr
    assert "resources/mechanical.fmu" in run.stderr and "cannot be extracted" in run.stderr
    assert not list(tmp_path.glob("cemg_ssp_*"))  # the import's folder went with the error


@pytest.mark.parametrize("old,new,words", [
    ('step_s="1e-05" ', "", ["cemg:Simulation has no step_s"]),
    ('seed="0"', 'seed="abc"', ["seed = 'abc'", "whole number"]),
    ('step_s="1e-05"', 'step_s="fast"', ["step_s = 'fast' is not a finite number"]),
    (LOG, f"<cemg:Label name=\"crack\" json='{{not json'/>{LOG}", ["cemg:Label 'crack'", "not valid JSON"]),
    (LOG, f"<cemg:Section name=\"study\" json='[[[[['/>{LOG}", ["cemg:Section 'study'", "not valid JSON"]),
], ids=["no step_s", "seed abc", "step_s text", "label json", "section json"])
def test_a_bad_annotation_is_one_line(tmp_path, capsys, members, old, new, words):
    refused(pack(tmp_path / "q.ssp", with_ssd(members, old, new)), tmp_path, capsys, *words)


# ---------------------------------------------------------------------------- 7. export

def test_export_to_an_existing_folder_is_one_line_and_leaves_nothing(tmp_path, capsys, gear_fmu, motor_fmu):
    target = tmp_path / "out"
    target.mkdir()
    assert cli_main(["ssp", "export", str(DEFAULT), "-o", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a folder" in err and "Traceback" not in err, err
    assert list(tmp_path.rglob("*")) == [target]  # no .part anywhere


PROFILED = """
[simulation]
step_s = 1e-5
duration_s = 0.002
[fmus.motor]
fmu = "InductionMotor"
[inputs]
file = "speed.csv"
interpolation = "hold"
[log]
variables = ["motor.w_m", "motor.T_e"]
"""


def test_a_profiled_input_travels_in_the_archive(tmp_path, motor_fmu):
    """An input given by an [inputs] profile: the export carries the table, and the archive runs to the
    same bits as the scenario (the profile read from inside the archive)."""
    import numpy as np

    from cemg.cosim.cosim_master import run_scenario

    (tmp_path / "speed.csv").write_text("time,motor.w_m\n0.0,100.0\n0.001,150.0\n")
    scenario = tmp_path / "profiled.toml"
    scenario.write_text(PROFILED)
    ssp = export_ssp(scenario, tmp_path / "profiled.ssp")
    with zipfile.ZipFile(ssp) as zf:
        assert zf.read("resources/inputs.csv") == (tmp_path / "speed.csv").read_bytes()
    (tmp_path / "speed.csv").unlink()  # the archive alone must be enough
    a = run_scenario(ssp, write=False, progress=False)
    (tmp_path / "speed.csv").write_text("time,motor.w_m\n0.0,100.0\n0.001,150.0\n")
    b = run_scenario(scenario, write=False, progress=False)
    assert a["motor.w_m"].iloc[-1] == 150.0
    for column in b.columns:
        np.testing.assert_array_equal(a[column].to_numpy(), b[column].to_numpy(), err_msg=column)


def test_a_file_parameter_cannot_reach_the_working_directory(tmp_path, capsys, members, monkeypatch):
    """A bare name that is not in the archive nor in the FMU's resources/ would be read by the GearPair FMU
    from the working directory: refused where such a file is there; the FMU's own tables still work."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("SECRET-TOKEN-7f3a9\n")
    m = with_ssd(members, '<ssv:String value="tvms_crack00.txt" />', '<ssv:String value="notes.txt" />', GEAR_SSV)
    err = refused(pack(tmp_path / "cwd.ssp", m), tmp_path, capsys, "'notes.txt'", "working directory")
    assert "SECRET" not in err
    (tmp_path / "tvms_crack00.txt").write_text("a file of the same name as the FMU's own table\n")
    sc = load_ssp(pack(tmp_path / "own.ssp", members), tmp_path / "w")  # found in the FMU's resources/ first
    assert sc.fmus["mechanical"].parameters["stiffness_table"] == "tvms_crack00.txt"


def test_a_table_file_the_scenario_names_travels_in_the_archive(tmp_path, gear_fmu, motor_fmu):
    """stiffness_table naming a file beside the scenario: the export carries it (the import would refuse a
    path outside the archive), and the archive alone runs to the same bits as the scenario."""
    import numpy as np

    from cemg.cosim.cosim_master import run_scenario

    (tmp_path / "src").mkdir()
    table = (ROOT / "fmu" / "GearPair" / "resources" / "tvms_crack00.txt").read_bytes()
    (tmp_path / "src" / "my_table.txt").write_bytes(table)
    scenario = tmp_path / "src" / "own_table.toml"
    scenario.write_text(DEFAULT.read_text().replace("settle_time_s = 1.0", "settle_time_s = 0.0")
                        .replace("duration_s = 4.0", "duration_s = 0.001")
                        .replace('stiffness_table = "tvms_crack00.txt"', 'stiffness_table = "my_table.txt"'))
    ssp = export_ssp(scenario, tmp_path / "own_table.ssp")
    with zipfile.ZipFile(ssp) as zf:
        assert zf.read("resources/mechanical/my_table.txt") == table
        assert b'value="resources/mechanical/my_table.txt"' in zf.read(GEAR_SSV)
    a = run_scenario(scenario, write=False, progress=False)
    (tmp_path / "src" / "my_table.txt").unlink()  # the archive alone must be enough
    b = run_scenario(ssp, write=False, progress=False)
    for column in a.columns:
        np.testing.assert_array_equal(b[column].to_numpy(), a[column].to_numpy(), err_msg=column)
