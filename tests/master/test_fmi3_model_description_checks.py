"""Model descriptions that lie about their own variables (findings 4 and 5 of i20): each refused in one line naming
the file, the variable, the attribute, its value and what is allowed, exit 2, before any instance; the FMUs are
our own test FMUs (tests/support/fmi3_fmus.py) with one attribute of their modelDescription.xml changed."""
from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cosim.errors import ConfigurationError
from cosim.master.fmi.files import open_fmu
from cosim.platform.model_description import ModelDescriptionError, read_model_description
from tests.support.fmi3_fmus import build_fmi3_fmu

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmi3_md_checks")
    return {kind: build_fmi3_fmu(kind, out) for kind in ("clocked", "state_space", "stair")}


def changed(fmu: Path, out: Path, *edits: tuple[str, str]) -> Path:
    """A copy of `fmu` whose modelDescription.xml has each (old, new) replaced once (old must occur)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(out, "w") as copy:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for old, new in edits:
                    assert old in text, old
                    text = text.replace(old, new, 1)
                data = text.encode()
            copy.writestr(item, data)
    return out


def refusal(fmu: Path) -> str:
    with pytest.raises(ModelDescriptionError) as caught:
        read_model_description(fmu)
    message = str(caught.value)
    assert "\n" not in message and str(fmu) in message
    return message


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})


TICK = 'intervalVariability="constant" intervalDecimal="0.1"'


def test_a_constant_clock_without_interval_decimal_is_refused_naming_clock_and_attribute(built, tmp_path):
    fmu = changed(built["clocked"], tmp_path / "NoInterval.fmu", (TICK, 'intervalVariability="constant"'))
    message = refusal(fmu)
    assert "'tick'" in message and "intervalDecimal" in message and "constant" in message
    with pytest.raises(ConfigurationError, match="'tick'.*intervalDecimal"):
        open_fmu("ctrl", fmu)  # before any binary is loaded or instance made
    for command in (("simulate", str(fmu), "--stop-time", "0.2", "--step", "0.1", "--out", "a.csv"),
                    ("info", str(fmu))):
        done = cli(*command, cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "'tick'" in lines[0] and "intervalDecimal" in lines[0], done.stderr
    assert not (tmp_path / "a.csv").exists()


def test_shift_decimal_may_be_absent_and_fixed_or_tunable_clocks_need_no_interval(built, tmp_path):
    no_shift = changed(built["clocked"], tmp_path / "NoShift.fmu", (' shiftDecimal="0.0"', ""))
    assert read_model_description(no_shift).modelVariables  # shiftDecimal defaults to 0
    for variability in ("fixed", "tunable"):
        fmu = changed(built["clocked"], tmp_path / f"{variability}.fmu",
                      (TICK, f'intervalVariability="{variability}"'))
        assert read_model_description(fmu).modelVariables  # the FMU tells its interval in Initialization Mode


@pytest.mark.parametrize("written, needs", [
    ('intervalDecimal="0"', "intervalDecimal='0'"), ('intervalDecimal="-0.1"', "intervalDecimal='-0.1'"),
    ('intervalDecimal="inf"', "intervalDecimal='inf'"), ('intervalDecimal="nan"', "intervalDecimal='nan'")])
def test_a_clock_interval_that_is_no_positive_finite_number_is_refused(built, tmp_path, written, needs):
    fmu = changed(built["clocked"], tmp_path / "Bad.fmu", ('intervalDecimal="0.1"', written))
    message = refusal(fmu)
    assert "'tick'" in message and needs in message and "> 0" in message


def test_a_negative_shift_is_refused(built, tmp_path):
    fmu = changed(built["clocked"], tmp_path / "Bad.fmu", ('shiftDecimal="0.0"', 'shiftDecimal="-1"'))
    assert "shiftDecimal='-1'" in refusal(fmu)


def test_clocks_naming_no_variable_is_refused_not_a_bare_key_error(built, tmp_path):
    fmu = changed(built["clocked"], tmp_path / "Clocks99.fmu", ('name="u" valueReference="3" causality="input" '
                  'variability="discrete" clocks="1"', 'name="u" valueReference="3" causality="input" '
                  'variability="discrete" clocks="99"'))
    message = refusal(fmu)
    assert re.search(r"variable 'u' \(line \d+\): clocks=\"99\": no variable has valueReference 99; clocks lists "
                     r"valueReferences of Clock variables", message), message
    done = cli("simulate", str(fmu), "--stop-time", "0.2", "--step", "0.1", cwd=tmp_path)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "clocks=\"99\"" in done.stderr


def test_clocks_naming_a_float64_is_refused(built, tmp_path):
    fmu = changed(built["clocked"], tmp_path / "ClocksFloat.fmu", ('clocks="1" description="u at the last',
                                                                   'clocks="3" description="u at the last'))
    message = refusal(fmu)
    assert "variable 'y'" in message and "valueReference 3 is the Float64 'u', not a Clock" in message


def test_two_variables_sharing_a_value_reference_are_refused(built, tmp_path):
    fmu = changed(built["clocked"], tmp_path / "Shared.fmu", ('name="alarm" valueReference="2"',
                                                              'name="alarm" valueReference="1"'))
    message = refusal(fmu)
    assert "variable 'alarm'" in message and "valueReference=\"1\" is also that of 'tick'" in message
    assert "unique" in message
    across_types = changed(built["clocked"], tmp_path / "Shared2.fmu", ('name="ticks" valueReference="5"',
                                                                       'name="ticks" valueReference="4"'))
    assert "is also that of 'y'" in refusal(across_types)  # FMI 3.0: unique across all variables, any type


@pytest.mark.parametrize("text", ["-1", "x", "4294967296", ""])
def test_a_value_reference_that_is_no_uint32_is_refused(built, tmp_path, text):
    fmu = changed(built["clocked"], tmp_path / "Vr.fmu", ('name="u" valueReference="3"',
                                                          f'name="u" valueReference="{text}"'))
    assert f"valueReference={text!r} is not allowed" in refusal(fmu)


def test_clocks_on_a_fixed_parameter_is_refused(built, tmp_path):
    md = read_model_description(built["stair"])
    parameter = next(v for v in md.modelVariables if v.causality == "parameter")
    fmu = changed(built["stair"], tmp_path / "ClockedParameter.fmu",
                  (f'name="{parameter.name}" valueReference="{parameter.valueReference}"',
                   f'name="{parameter.name}" valueReference="{parameter.valueReference}" clocks="0"'))
    message = refusal(fmu)
    assert f"variable '{parameter.name}'" in message and "clocks=" in message


def test_derivative_previous_dimension_and_structure_references_are_checked(built, tmp_path):
    text = zipfile.ZipFile(built["state_space"]).read("modelDescription.xml").decode()
    derivative = re.search(r'derivative="(\d+)"', text)
    dimension = re.search(r'<Dimension valueReference="(\d+)"/>', text)
    output = re.search(r'<Output valueReference="(\d+)"', text)
    cases = []
    if derivative:
        cases.append(((derivative.group(0), 'derivative="999"'), 'derivative="999": no variable has valueReference'))
    if dimension:
        cases.append(((dimension.group(0), '<Dimension valueReference="998"/>'), "Dimension valueReference"))
    clocked = zipfile.ZipFile(built["clocked"]).read("modelDescription.xml").decode()
    assert '<Output valueReference="4"/>' in clocked
    cases_clocked = [
        (('<Output valueReference="4"/>', '<Output valueReference="97"/>'), "ModelStructure Output"),
        (('<Output valueReference="4"/>', '<Output valueReference="3"/>'), "an Output names an output variable"),
        (('<Output valueReference="4"/>', '<Output valueReference="4" dependencies="3 96"/>'),
         "no variable has valueReference 96"),
        (('<Output valueReference="4"/>', '<Output valueReference="4"/><InitialUnknown valueReference="4" '
          'dependencies="94"/>'), "ModelStructure InitialUnknown"),
        (('<Output valueReference="4"/>', '<Output valueReference="4"/><EventIndicator valueReference="93"/>'),
         "ModelStructure EventIndicator"),
        (('<Output valueReference="4"/>', '<Output valueReference="4"/><ContinuousStateDerivative '
          'valueReference="3"/>'), "a ContinuousStateDerivative names a derivative"),
        (('<Output valueReference="4"/>', '<Output valueReference="4" dependencies="3" dependenciesKind="'
          'discrete discrete"/>'), "dependenciesKind has 2 entries for 1 dependencies"),
        (('name="y" valueReference="4" causality="output" variability="discrete"',
          'name="y" valueReference="4" causality="output" variability="discrete" previous="95"'),
         'previous="95": no variable has valueReference 95'),
        (('name="y" valueReference="4" causality="output" variability="discrete"',
          'name="y" valueReference="4" causality="output" variability="discrete" previous="5"'),
         "previous=\"5\" is the Int32 'ticks'"),
        (('name="y" valueReference="4" causality="output" variability="discrete"',
          'name="y" valueReference="4" causality="output" variability="discrete" derivative="1"'),
         "derivative=\"1\" is the Clock 'tick'"),
    ]
    for n, (edit, needs) in enumerate(cases):
        assert needs in refusal(changed(built["state_space"], tmp_path / f"ss{n}.fmu", edit))
    for n, (edit, needs) in enumerate(cases_clocked):
        assert needs in refusal(changed(built["clocked"], tmp_path / f"c{n}.fmu", edit))
    assert output  # the state-space FMU has outputs: the unchanged descriptions pass
    for fmu in built.values():
        assert read_model_description(fmu).modelVariables


@pytest.mark.parametrize("written, needs", [
    ('intervalCounter="0" resolution="10"', "intervalCounter='0'"),
    ('intervalCounter="1" resolution="0"', "resolution='0'"),
    ('intervalCounter="1.5"', "intervalCounter='1.5'"),
    ('intervalCounter="1" shiftCounter="-1"', "shiftCounter='-1'")])
def test_a_clock_interval_as_a_fraction_must_be_whole_numbers(built, tmp_path, written, needs):
    fmu = changed(built["clocked"], tmp_path / "Bad.fmu", ('intervalDecimal="0.1"', written))
    message = refusal(fmu)
    assert "'tick'" in message and needs in message and "whole number" in message


def test_a_constant_clock_with_an_interval_counter_needs_no_interval_decimal(built, tmp_path):
    fmu = changed(built["clocked"], tmp_path / "Counter.fmu", ('intervalDecimal="0.1"',
                                                               'intervalCounter="1" resolution="10"'))
    assert read_model_description(fmu).modelVariables
