"""Findings 7 and 8 of i20: a Float32 start value is a finite number that rounds to a finite float32 (numpy decides
what rounds to one), and an array or an element of one named by --set, a start value or --record gets the array
refusal, with suggestions that never offer arrays. Each refusal one line, exit 2, before any output."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.master.start_values import OptionText, StartValueError, check_system
from cosim.master.system import Component, System

ROOT = Path(__file__).resolve().parents[2]
ARRAY = "this master connects, records and sets FMI 3.0 scalars only"


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})


def one_line_refusal(done: subprocess.CompletedProcess) -> str:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, (done.returncode, done.stderr)
    return lines[0]


def set_float32(fmu, value):
    system = System(components=(Component("f", fmu.path, {"u_Float32": value}),), record=())
    return check_system(system).components[0].start_values["u_Float32"]


def rounds_to_finite_float32(x: float) -> bool:
    with np.errstate(over="ignore"):
        return bool(np.isfinite(np.float32(x)))


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "NaN", "1e400"])
def test_a_float32_refuses_what_is_no_finite_number(fmi3_feedthrough_fmu, text):
    with pytest.raises(StartValueError, match=r"f\.u_Float32 = .* is not allowed; it is a Float32 and needs a "
                                              "finite number"):
        set_float32(fmi3_feedthrough_fmu, OptionText(text))
    with pytest.raises(StartValueError, match="needs a finite number"):
        set_float32(fmi3_feedthrough_fmu, float(text))  # as a system file's start value


def test_a_float32_takes_what_rounds_to_its_largest_value_and_refuses_beyond(fmi3_feedthrough_fmu):
    flt_max = float(np.finfo(np.float32).max)
    taken = [flt_max, 3.4028235e38, float(str(np.float32(flt_max))), -3.4028235e38,
             float(np.nextafter(2.0**128 - 2.0**103, 0.0))]
    refused = [2.0**128 - 2.0**103, 3.5e38, -3.5e38, 1e39]
    for value in taken:
        assert rounds_to_finite_float32(value), value  # numpy's rounding is the judge
        assert set_float32(fmi3_feedthrough_fmu, OptionText(repr(value))) == value
    for value in refused:
        assert not rounds_to_finite_float32(value), value
        with pytest.raises(StartValueError, match="a Float32 holds at most 3.4028234663852886e"):
            set_float32(fmi3_feedthrough_fmu, OptionText(repr(value)))


def test_float32_from_the_command_line(fmi3_feedthrough_fmu, tmp_path):
    fmu = str(fmi3_feedthrough_fmu.path)
    for text in ("nan", "inf"):
        line = one_line_refusal(cli("simulate", fmu, "--set", f"u_Float32={text}", "--out", "a.csv", cwd=tmp_path))
        assert "u_Float32" in line and "finite number" in line
    assert not (tmp_path / "a.csv").exists()
    done = cli("simulate", fmu, "--set", "u_Float32=3.4028235e38", "--record", "y_Float32", "--out", "b.csv",
               cwd=tmp_path)
    assert done.returncode == 0, done.stderr


def test_an_array_element_start_value_gets_the_array_refusal(fmi3_state_space_fmu):
    for name in ("u[1]", "u[1,2]", "u", "A[2][1]"):
        system = System(components=(Component("s", fmi3_state_space_fmu.path, {name: 2.0}),), record=())
        with pytest.raises(StartValueError) as caught:
            check_system(system)
        base = name.split("[")[0]
        assert f"s.{base} is an array (dimensions [" in str(caught.value) and ARRAY in str(caught.value)
    system = System(components=(Component("s", fmi3_state_space_fmu.path, {"uu": 2.0}),), record=())
    with pytest.raises(StartValueError) as caught:
        check_system(system)
    assert "has no variable 'uu'" in str(caught.value) and "'u'" not in str(caught.value)  # arrays never suggested


def test_array_names_from_the_command_line(fmi3_state_space_fmu, tmp_path):
    fmu = str(fmi3_state_space_fmu.path)
    for args, array in ((("--set", "u[1]=2"), "u"), (("--record", "y[1]"), "y"), (("--record", "y"), "y"),
                        (("--record", "x*"), "x0"), (("--record", "[xy]"), "y")):
        line = one_line_refusal(cli("simulate", fmu, *args, "--out", "a.csv", cwd=tmp_path))
        assert f".{array} is an array (dimensions [2])" in line and ARRAY in line, line
    line = one_line_refusal(cli("simulate", fmu, "--record", "zz*", "--out", "a.csv", cwd=tmp_path))
    assert "matches no variable" in line
    offered = line.split("e.g.", 1)[1]
    for array in ("A", "B", "C", "D", "x0", "u", "y", "x"):
        assert f"StateSpace3.{array}," not in offered + ",", line
    assert not (tmp_path / "a.csv").exists()



def test_an_ssp_parameter_on_an_array_element_gets_the_array_refusal(fmi3_state_space_fmu):
    from lxml import etree

    from cosim.formats.ssp.namespaces import SSV
    from cosim.formats.ssp.values import SspError, add_parameters
    from cosim.master.start_values import fmu_variables

    variables = fmu_variables(fmi3_state_space_fmu.path)
    for name, needs in (("s.u[1]", "s.u is an array (dimensions [2])"), ("s.A", "s.A is an array (dimensions [2, 2])"),
                        ("s.uu", "has no variable 'uu'")):
        xml = (f'<ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" name="p"><ssv:Parameters>'
               f'<ssv:Parameter name="{name}"><ssv:Real value="2"/></ssv:Parameter></ssv:Parameters>'
               '</ssv:ParameterSet>')
        with pytest.raises(SspError) as caught:
            add_parameters({}, etree.fromstring(xml), "s.", variables, "s", "x.ssp: p.ssv")
        message = str(caught.value)
        assert needs in message and "\n" not in message, message
        assert "'u'" not in message and "'A'" not in message  # arrays are never suggested
