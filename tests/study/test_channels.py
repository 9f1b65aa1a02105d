"""Channel roles declared in the scenario (``[channels]``), the Case's scenario built without a TOML round trip,
a grid that sets one knob twice, and the shape of the study package (no FMU alias in its code, no function over
100 lines, no import circle)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from cemg.cosim.scenario import ScenarioError, parse_scenario
from cemg.study.case import SCENARIO_DIR, Case, CaseError
from cemg.study.channels import channels_of, channels_of_results, shipped_channels
from cemg.study.sweep_spec import TOP_KEYS as SPEC_TABLES, SweepSpecError, load_spec

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

STUDY = Path(__file__).resolve().parents[2] / "study"


def _renamed_template(tmp_path: Path) -> Path:
    """The shipped default scenario with its FMUs under other aliases (gear, motor)."""
    text = (SCENARIO_DIR / "default.toml").read_text().replace("mechanical", "gear").replace("electrical", "motor")
    path = tmp_path / "renamed.toml"
    path.write_text(text)
    return path


def test_a_case_puts_its_knobs_into_the_fmus_its_template_declares(tmp_path):
    """The gear pair is the FMU of the angle channel and the motor the FMU of the current channel, whatever
    their aliases: a template with other aliases gets the load, the table and the supply in the right FMUs."""
    case = Case(crack_percent=40, load="50lb", V_ll_V=380.0, template=str(_renamed_template(tmp_path)))
    doc = case.scenario_doc()
    assert set(doc["fmus"]) == {"gear", "motor"}
    assert doc["fmus"]["gear"]["parameters"]["T_L"] == case.torque_Nm
    assert doc["fmus"]["gear"]["parameters"]["stiffness_table"] == "tvms_crack40_50lb.txt"
    assert doc["fmus"]["motor"]["parameters"]["V_ll"] == 380.0
    sc = case.scenario()
    assert channels_of(sc).vibration == "gear.y_p" and channels_of(sc).current == "motor.i_as"


def test_the_case_scenario_is_the_scenario_its_text_parses_to():
    """Built from the document with no TOML round trip, the Scenario is the one the parser makes of the text it
    records (the parser is the reference), channels included."""
    sc = Case(crack_percent=20, gear_torque_Nm=4.0, f_s_Hz=60.0).scenario(duration_s=0.5, log=["mechanical.w_g"])
    assert sc == parse_scenario(sc.text, source=sc.source, base_dir=sc.base_dir)
    assert sc.channels == shipped_channels()


def test_a_scenario_without_channels_gets_the_shipped_roles_and_one_with_some_gets_only_those():
    text = (SCENARIO_DIR / "default.toml").read_text()
    doc = tomllib.loads(text)
    bare = text.split("[channels]")[0] + "[log]" + text.split("[log]")[1]
    assert parse_scenario(bare).channels.declared() == {}
    assert channels_of(parse_scenario(bare)) == shipped_channels()
    assert shipped_channels().declared() == doc["channels"]
    own = bare.replace("[log]", '[channels]\nvibration = "mechanical.a_yp"\n\n[log]')
    assert channels_of(parse_scenario(own)).declared() == {"vibration": "mechanical.a_yp"}
    # a results file whose recorded scenario is not TOML (an old or foreign one) gets the shipped roles
    assert channels_of_results({"scenario": "not = [toml"}) == shipped_channels()


@pytest.mark.parametrize("table, message", [
    ('speedd = "mechanical.w_p"', r"test\.toml: \[channels\] unknown role\(s\) \['speedd'\]; allowed: \['vibration', "),
    ('angle = "gear.theta_p"', r"test\.toml: \[channels\] 'gear.theta_p': no FMU with alias 'gear'; aliases: "),
    ("current = 3", r"test\.toml: \[channels\] current = 3 must be a string"),
    ('current = "i_as"', r"test\.toml: \[channels\] 'i_as' must be \"alias.variable\""),
])
def test_bad_channels_are_one_line_naming_the_file_and_what_is_allowed(table, message):
    text = (SCENARIO_DIR / "default.toml").read_text()
    bad = text.split("[channels]")[0] + f"[channels]\n{table}\n\n[log]" + text.split("[log]")[1]
    with pytest.raises(ScenarioError, match=message) as info:
        parse_scenario(bad, source="test.toml")
    assert "\n" not in str(info.value)


def test_a_template_without_an_angle_channel_is_refused_by_the_case(tmp_path):
    text = (SCENARIO_DIR / "default.toml").read_text()
    path = tmp_path / "no_angle.toml"
    path.write_text(text.replace('angle = "mechanical.theta_p"\n', ""))
    with pytest.raises(CaseError, match=r"case crack00_25lb_no_angle: template .*no_angle\.toml: the scenario's \[channels\] "
                                        r"declares no angle"):
        Case(template=str(path)).scenario_doc()


def _spec(tmp_path: Path, grid: str) -> Path:
    path = tmp_path / "twice.toml"
    path.write_text(f'[sweep]\nscenario = "default"\n[grid]\n{grid}\n[analysis]\n'
                    'channels = { vibration = "mechanical.y_p" }\n')
    return path


@pytest.mark.parametrize("grid, keys", [
    ('V_ll_V = [380.0]\n"electrical.V_ll" = [400.0]', ("grid.V_ll_V", 'grid."electrical.V_ll"')),
    ('f_s_Hz = [60.0]\n"electrical.f_s" = [50.0]', ("grid.f_s_Hz", 'grid."electrical.f_s"')),
    # every case writes the load torque: a T_L axis beside a case knob would silently win over the load label
    ('crack_percent = [0, 20]\n"mechanical.T_L" = [3.0]', ("grid.crack_percent", 'grid."mechanical.T_L"')),
])
def test_a_grid_that_sets_a_knob_twice_is_an_error_naming_the_spec_and_both_keys(tmp_path, grid, keys):
    path = _spec(tmp_path, grid)
    with pytest.raises(SweepSpecError) as info:
        load_spec(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: grid sets ") and all(k in msg for k in keys) and "\n" not in msg


def test_a_parameter_axis_the_case_does_not_write_is_allowed(tmp_path):
    spec = load_spec(_spec(tmp_path, 'crack_percent = [0, 20]\n"electrical.V_ll" = [380.0, 400.0]'))
    assert spec.parameter_axes == ["electrical.V_ll"]
    assert spec.angle_channel == shipped_channels().angle   # the scenario's, as no angle_channel is given


# ------------------------------------------------------------------------------- the shape of the package

def _code_strings(tree: ast.AST) -> list[str]:
    """Every string literal of a module's code (f-string pieces included), docstrings left out."""
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and n.body
            and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
            and id(n) not in docs]


def test_no_fmu_alias_is_written_into_the_study_code():
    """The aliases of the shipped scenarios appear in their files (and the sweep specs), never in the study's
    code: it reads roles from ``[channels]``. ``grid`` is also the name of a sweep spec's [grid] table (whose
    keys the spec's messages spell ``grid.<axis>``), so the aliases that are spec tables are not searched."""
    aliases = set()
    for f in SCENARIO_DIR.glob("*.toml"):
        aliases |= set(tomllib.loads(f.read_text())["fmus"])
    assert {"mechanical", "electrical", "grid", "brake"} <= aliases
    aliases -= SPEC_TABLES
    found = []
    for f in sorted(STUDY.glob("*.py")):
        for s in _code_strings(ast.parse(f.read_text())):
            if s in aliases or any(s.startswith(f"{a}.") for a in aliases):
                found.append(f"{f.name}: {s!r}")
    assert not found


def _functions(path: Path):
    for n in ast.walk(ast.parse(path.read_text())):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield n.name, n.end_lineno - n.lineno + 1


def test_no_function_of_the_study_or_the_scenario_parser_is_over_100_lines():
    files = [*sorted(STUDY.glob("*.py")), STUDY.parent / "cosim" / "scenario.py"]
    long = [f"{f.name}:{name} {n}" for f in files for name, n in _functions(f) if n > 100]
    assert not long


def test_the_study_modules_import_one_another_without_a_circle():
    """Lazy imports included: a circle hidden in a function is still a circle."""
    deps = {}
    for f in STUDY.glob("*.py"):
        found = set()
        for n in ast.walk(ast.parse(f.read_text())):
            names = ([n.module] + [f"{n.module}.{a.name}" for a in n.names]) if isinstance(n, ast.ImportFrom) \
                and n.module else [a.name for a in n.names] if isinstance(n, ast.Import) else []
            found |= {m.split(".")[2] for m in names if m.startswith("cemg.study.") and len(m.split(".")) > 2}
        deps[f.stem] = found & {g.stem for g in STUDY.glob("*.py")} - {f.stem}

    def reaches(start, goal, seen=()):
        return any(d == goal or (d not in seen and reaches(d, goal, (*seen, d))) for d in deps[start])

    circles = sorted(m for m in deps if reaches(m, m))
    assert not circles, {m: sorted(deps[m]) for m in circles}


def test_the_report_modules_split_tables_figures_and_text():
    """report.py orchestrates; the tables know nothing of figures or text, the text nothing of figures."""
    import cemg.study.report as report
    from cemg.study import report_figures, report_tables, report_text

    assert report.write_all and report.write_tables is report_tables.write_tables
    assert report.snr_label is report_text.snr_label and report.fig_tsa is report_figures.fig_tsa
    src = {m.__name__: Path(m.__file__).read_text() for m in (report_tables, report_text)}
    assert "report_figures" not in src["cemg.study.report_text"]
    assert "report_text" not in src["cemg.study.report_tables"] and "report_figures" not in src["cemg.study.report_tables"]
