"""Hand-edited SSD/SSV files: every value that does not fit its variable, every undeclared connector and every
structure the reader would drop is refused in one line naming the archive, the member and its line; SSVs of any
shape never give a traceback or exit 1."""
import re
import zipfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.support.bad_input import refused
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import SspError, read_ssp, write_ssp

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def members(controller_fmu, plant_fmu, tmp_path_factory):
    path = tmp_path_factory.mktemp("ssv") / "loop.ssp"
    write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1.0, "law": 1}, {"J": 0.2}), path,
              stop_time=0.01)
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def edited(members, tmp_path, member: str, old: bytes, new: bytes):
    assert old in members[member], (old, members[member][:400])
    path = tmp_path / "edited.ssp"
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data.replace(old, new, 1) if name == member else data)
    return path


def parameter(name: str, kind: str, value: str) -> bytes:
    return f'<ssv:Parameter name="{name}">\n      <ssv:{kind} value="{value}" />\n    </ssv:Parameter>'.encode()


LAW = parameter("law", "Integer", "1")
J = parameter("J", "Real", "0.2")
SSV_CASES = [  # (member, old, new, texts the message names)
    ("resources/ctrl.ssv", LAW, parameter("law", "Real", "2.7"), ["resources/ctrl.ssv (line", "a Real value (2.7)",
                                                                  "ctrl.law, which is an Integer"]),
    ("resources/ctrl.ssv", LAW, parameter("law", "Integer", "4"), ["ctrl.law = 4 is outside its declared range"]),
    ("resources/ctrl.ssv", LAW, parameter("law", "Boolean", "true"), ["a Boolean value (true)"]),
    ("resources/plant.ssv", J, parameter("J", "Boolean", "1"), ["resources/plant.ssv", "plant.J, which is a Real"]),
    ("resources/plant.ssv", J, parameter("j", "Real", "0.2"), ["resources/plant.ssv (line", "no variable 'j'",
                                                               "did you mean 'J'"]),
    ("resources/plant.ssv", J, parameter("J", "Real", "NaN"), ["'NaN' is not allowed; it must be a finite number"]),
    ("resources/plant.ssv", J, parameter("J", "Real", "INF"), ["'INF'"]),
    ("resources/plant.ssv", J, parameter("J", "Real", "-1"), ["plant.J = -1.0 is outside its declared range >= 0"]),
    ("resources/plant.ssv", J, parameter("q", "Real", "1"), ["plant.q is an output"]),
    ("resources/plant.ssv", J, parameter("tau_cmd", "Real", "1"), ["plant.tau_cmd: the input is connected to ctrl.tau"]),
    ("resources/plant.ssv", J, J + b"\n    " + parameter("J", "Real", "0.3"), ["parameter 'J' is given twice"]),
    ("resources/ctrl.ssv", LAW, parameter("law", "String", "PD"), ["a String value (PD) cannot set ctrl.law, which is "
                                                                   "an Integer"]),
    ("resources/ctrl.ssv", LAW, parameter("law", "Enumeration", "PD"), ["an Enumeration value (PD) cannot set ctrl.law"]),
    ("resources/ctrl.ssv", LAW, parameter("law", "Binary", "00"), ["Binary values are not supported"]),
    ("SystemStructure.ssd", b'endConnector="tau_cmd"', b'endConnector="tau_cmdx"',
     ["SystemStructure.ssd (line", "declares no connector 'tau_cmdx'", "did you mean 'tau_cmd'"]),
    ("SystemStructure.ssd", b'stopTime="0.01"', b'stopTime="NaN"', ["stopTime = 'NaN' is not allowed"]),
    ("SystemStructure.ssd", b"</ssd:Elements>", b'<ssd:System name="inner" />\n    </ssd:Elements>',
     ["nested system 'inner' is not supported"]),
]


@pytest.mark.parametrize("member,old,new,named", SSV_CASES, ids=[" ".join(c[3])[:50] for c in SSV_CASES])
def test_bad_ssp_value_is_one_line_exit_2(members, tmp_path, capsys, member, old, new, named):
    path = edited(members, tmp_path, member, old, new)
    refused(capsys, ["simulate", path, "--step", "1e-3", "--quiet", "--out", tmp_path / "r.csv"], str(path), *named)
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("text,value", [("1", True), ("0", False), ("true", True), ("false", False), (" true ", True)])
def test_xs_boolean_reads_all_four_spellings(text, value):
    from types import SimpleNamespace

    from lxml import etree

    from cosim.formats.ssp.values import add_parameters
    xml = (f'<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" '
           f'name="s"><ssv:Parameters><ssv:Parameter name="flag"><ssv:Boolean value="{text}"/></ssv:Parameter>'
           '</ssv:Parameters></ssv:ParameterSet>')
    flag = SimpleNamespace(name="flag", type="Boolean", causality="parameter", variability="fixed", min=None,
                           max=None, declaredType=None)
    values = {}
    add_parameters(values, etree.fromstring(xml), "", {"flag": flag}, "c", "x.ssv")
    assert values == {"flag": value}
    with pytest.raises(SspError, match="Boolean value 'yes' is not allowed"):
        add_parameters({}, etree.fromstring(xml.replace(f'value="{text}"', 'value="yes"')), "", {"flag": flag}, "c",
                       "x.ssv")


def test_integer_value_may_set_a_real(members, tmp_path):
    path = edited(members, tmp_path, "resources/plant.ssv", J, parameter("J", "Integer", "2"))
    system = read_ssp(path, tmp_path / "fmus")
    assert {c.name: c for c in system.components}["plant"].start_values["J"] == 2.0


def test_written_ssd_and_ssv_have_one_element_a_line(members):
    for name in ("SystemStructure.ssd", "resources/ctrl.ssv"):
        lines = members[name].decode().splitlines()
        assert len(lines) > 10 and all(line.count("<") <= 2 for line in lines), name


junk = st.one_of(st.text(max_size=6), st.sampled_from(["1", "0", "true", "NaN", "-INF", "1e400", "2.5", " 3 ",
                                                       "4294967298", "-1", ""]))


@SETTINGS
@given(kind=st.sampled_from(["Real", "Integer", "Boolean", "Enumeration", "String"]), value=junk,
       name=st.sampled_from(["J", "q", "tau_cmd", "seed", "j", "sea_wn", "noise_std"]))
def test_ssv_values_of_any_kind_never_give_a_traceback(members, tmp_path, capsys, kind, value, name):
    escaped = re.sub(r'[<>&"\x00-\x1f]', "", value)
    path = edited(members, tmp_path, "resources/plant.ssv", J, parameter(name, kind, escaped))
    from cosim.cli import main
    code = main(["simulate", str(path), "--step", "1e-3", "--quiet", "--out", str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code in (0, 2) and err.count("\n") == (0 if code == 0 else 1) and "Traceback" not in err, err
    if code == 2:  # named by the SSV file, or by the FMU's own reason at the dry initialization
        assert "resources/plant.ssv" in err or "phd-cosim simulate: plant: " in err, err
