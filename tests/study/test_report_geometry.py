"""The reference study's report names the crack geometry its cases simulate, read from the stiffness table the
largest crack runs with: the seed paper's study reproduces one geometry, and the FE shows the geometry decides
how much stiffness a crack takes."""
from types import SimpleNamespace

from cemg.study.case import Case
from cemg.study.report_text import crack_geometry_sentence
from cemg.stiffness.table_file import read_table


def test_the_study_report_names_the_geometry_of_its_largest_crack():
    cfg = SimpleNamespace(cracks=(0, 20, 40, 60), loads=("25lb", "50lb"))
    sentence = crack_geometry_sentence(cfg)
    model = read_table(Case(crack_percent=60, load="25lb").table_path()).header["crack_model"]
    assert model in sentence and "at 45 deg to the centreline" in model
    assert "Tian's straight crack at 45 deg" in sentence and "crack60_25lb" in sentence
    assert crack_geometry_sentence(SimpleNamespace(cracks=(0,), loads=("25lb",))) == "Crack geometry: no cracked case."
