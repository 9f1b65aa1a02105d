"""Parameter bindings of the SSP system itself (not of a component): a value named ``<component>.<variable>``,
the form OMSimulator writes for values set on the system, reaches that component as if the component bound it
(the same bits); a name that is no component's variable, or a value bound on the system and on the component,
is one line."""
import re

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.ssp import load_ssp

from test_hostile_ssp import SSD, export_short_default, members_of, pack, refused, with_ssd



@pytest.fixture(scope="module")
def members(tmp_path_factory, gear_fmu, motor_fmu):
    """name -> bytes of the default scenario (short windows) exported as an SSP (the motor's values on it)."""
    return members_of(export_short_default(tmp_path_factory.mktemp("exported")))


ELECTRICAL_BINDING = '<ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/electrical.ssv" />'


def system_binding(values: dict) -> str:
    """An inline ssd:ParameterBinding of the system with name -> (SSV type, value, unit or None)."""
    params = "".join(f'<ssv:Parameter name="{n}"><ssv:{t} value="{v}"{f" unit={chr(34)}{u}{chr(34)}" if u else ""} />'
                     f'</ssv:Parameter>' for n, (t, v, u) in values.items())
    return ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
            '<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" '
            f'name="system"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
            '</ssd:ParameterBinding></ssd:ParameterBindings>')


def on_system(members, values: dict, drop_component_binding: bool = True) -> dict:
    """The exported archive with ``values`` bound on its system (and the motor's own binding removed)."""
    m = members
    if drop_component_binding:
        text = members[SSD].decode()
        bindings = re.search(r"<ssd:ParameterBindings>\s*" + re.escape(ELECTRICAL_BINDING) + r"\s*</ssd:ParameterBindings>",
                             text)
        m = {**members, SSD: text.replace(bindings.group(0), "").encode()}
    return with_ssd(m, "<ssd:Elements>", system_binding(values) + "<ssd:Elements>")


MOTOR = {"electrical.V_ll": ("Real", "380.0", "V"), "electrical.f_s": ("Real", "50.0", "Hz"),
         "electrical.P": ("Integer", "4", None)}


def test_a_system_binding_reaches_the_component_as_its_own_binding_does(tmp_path, members):
    by_system = pack(tmp_path / "system.ssp", on_system(members, MOTOR))
    assert load_ssp(by_system, tmp_path / "w").fmus["electrical"].parameters == {"V_ll": 380.0, "f_s": 50.0, "P": 4}
    ssv = members["resources/electrical.ssv"].decode()
    assert '<ssv:Real value="400.0" unit="V" />' in ssv
    by_component = pack(tmp_path / "component.ssp", {**members, "resources/electrical.ssv": ssv.replace(
        '<ssv:Real value="400.0" unit="V" />', '<ssv:Real value="380.0" unit="V" />').encode()})
    a = run_scenario(by_system, write=False, progress=False)
    b = run_scenario(by_component, write=False, progress=False)
    assert a.attrs["metadata"]["fmus"]["electrical"]["parameter_values"]["V_ll"] == 380.0
    assert list(a.columns) == list(b.columns)
    for column in a.columns:
        np.testing.assert_array_equal(a[column].to_numpy(), b[column].to_numpy(), err_msg=column)
    # and the value acted: 400 V gives other currents
    c = run_scenario(pack(tmp_path / "400.ssp", members), write=False, progress=False)
    assert not np.array_equal(a["electrical.i_as"].to_numpy(), c["electrical.i_as"].to_numpy())


@pytest.mark.parametrize("values, drop, words", [
    ({"V_ll": ("Real", "380.0", "V")}, True, ("system 'default_short'", "'V_ll' names no component's variable",
                                              "<component>.<variable>", "['electrical', 'mechanical']")),
    ({"motor.V_ll": ("Real", "380.0", "V")}, True, ("'motor.V_ll' names no component's variable",)),
    ({"electrical.V_ll": ("Real", "380.0", "V")}, False,
     ("'electrical.V_ll' is bound on the system and on component 'electrical'", "bind it once")),
])
def test_a_system_binding_this_reader_cannot_place_is_one_line(tmp_path, capsys, members, values, drop, words):
    refused(pack(tmp_path / "bad.ssp", on_system(members, values, drop)), tmp_path, capsys, *words)
