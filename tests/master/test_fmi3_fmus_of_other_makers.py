"""The master (`phd-cosim simulate X.fmu`, a subprocess as a user runs it) on the FMI 3.0 test FMUs of other makers'
kinds (tests/support/fmi3_fmus.py) gives fmpy.simulate_fmu's rows (FMI 3.0 CS; the master instantiates without
Event Mode, so fmpy runs without it too) and the closed forms: the stair of time events, the feedthrough of every
type, the bouncing ball, the resource gain, the failure FMU's terminate request. Discard, Error and Fatal end the
run with exit 1, the rows kept and one line naming the FMU, the function and the time; after Fatal no call follows
(the FMU aborts the process on any). The array model is refused by name before any work; the clocked FMUs run."""
from __future__ import annotations

import csv
import math

import fmpy
import numpy as np
import pytest

from tests.support.cli_run import cli
from tests.support.fmi3_closed_forms import ball, ball_impacts

pytestmark = [pytest.mark.gcc, pytest.mark.timeout(180)]


def master(fmu, tmp_path, *args):
    """(exit code, stderr, rows as {column: list}) of `phd-cosim simulate fmu --out rows.csv *args`."""
    out = tmp_path / "rows.csv"
    run = cli("simulate", fmu.path, "--out", out, *args)
    columns = {}
    if out.exists():
        with open(out, newline="") as f:
            rows = list(csv.reader(f))
        columns = {name: [row[i] for row in rows[1:]] for i, name in enumerate(rows[0])}
    return run.returncode, run.stderr, columns


def numbers(column, kind=float):
    return [(value == "True") if kind is bool else kind(value) for value in column]


def fmpy_rows(fmu, **kwargs):
    return fmpy.simulate_fmu(str(fmu.path), fmi_type="CoSimulation", **kwargs)


def same_rows(columns, reference, prefix, names, atol=0.0):
    """The master's rows equal fmpy's: same times (to 1e-12 s) and values (exactly, or to atol for floats)."""
    assert np.allclose(numbers(columns["time"]), reference["time"], rtol=0, atol=1e-12)
    for name in names:
        expected = reference[name]
        kind = bool if expected.dtype == np.bool_ else float if expected.dtype.kind == "f" else int
        got = numbers(columns[f"{prefix}.{name}"], kind)
        if kind is float:
            assert np.allclose(got, expected, rtol=0, atol=atol), name
        else:
            assert got == list(expected), name


def test_the_stair_equals_fmpy_and_its_closed_form(fmi3_stair_fmu, tmp_path):
    code, err, columns = master(fmi3_stair_fmu, tmp_path)
    assert code == 0, err
    same_rows(columns, fmpy_rows(fmi3_stair_fmu, output_interval=0.1), "Stair3", ("counter", "y"))
    times = numbers(columns["time"])
    assert numbers(columns["Stair3.counter"], int) == [math.floor(t / 0.25 + 1e-9) for t in times]


def test_the_stair_on_a_step_that_is_no_divisor_of_its_period(fmi3_stair_fmu, tmp_path):
    """Without Event Mode the FMU handles its time events inside fmi3DoStep: a 0.2 s step sees them at its end."""
    code, err, columns = master(fmi3_stair_fmu, tmp_path, "--step", "0.2", "--stop-time", "1.2")
    assert code == 0, err
    same_rows(columns, fmpy_rows(fmi3_stair_fmu, output_interval=0.2, stop_time=1.2), "Stair3", ("counter",))
    assert numbers(columns["Stair3.counter"], int) == [0, 0, 1, 2, 3, 4, 4]


def test_the_feedthrough_passes_every_type_it_records(fmi3_feedthrough_fmu, tmp_path):
    sets = {"u_Float32": "0.1", "u_Float64": "-1e308", "u_Int8": "-128", "u_UInt8": "255", "u_Int16": "-32768",
            "u_UInt16": "65535", "u_Int32": "-2147483648", "u_UInt32": "4294967295", "u_Boolean": "true"}
    code, err, columns = master(fmi3_feedthrough_fmu, tmp_path, *(a for k, v in sets.items()
                                                                  for a in ("--set", f"{k}={v}")))
    assert code == 0, err
    starts = {k: (v == "true" if k == "u_Boolean" else float(v) if "Float" in k else int(v))
              for k, v in sets.items()}
    reference = fmpy_rows(fmi3_feedthrough_fmu, output_interval=0.1, start_values=starts)
    names = [k.replace("u_", "y_") for k in sets]
    same_rows(columns, reference, "Feedthrough3", names)
    assert numbers(columns["Feedthrough3.y_Float32"])[0] == float(np.float32(0.1))
    assert numbers(columns["Feedthrough3.y_UInt32"], int)[-1] == 2**32 - 1


def test_the_feedthrough_sets_64_bit_integers_strings_and_binaries_without_complaint(fmi3_feedthrough_fmu,
                                                                                    tmp_path):
    code, err, columns = master(fmi3_feedthrough_fmu, tmp_path, "--set", "u_Int64=-9223372036854775808",
                                "--set", "u_UInt64=18446744073709551615", "--set", "u_String=hello",
                                "--set", "u_Binary=00ff10")
    assert code == 0, err


@pytest.mark.parametrize("setting, why", [("u_UInt8=256", "UInt8"), ("u_Int8=-129", "Int8"),
                                          ("u_UInt64=-1", "UInt64")])
def test_out_of_range_integers_are_refused_in_one_line(fmi3_feedthrough_fmu, tmp_path, setting, why):
    code, err, columns = master(fmi3_feedthrough_fmu, tmp_path, "--set", setting)
    assert code == 2 and len(err.strip().splitlines()) == 1 and why in err and not columns, err


@pytest.mark.parametrize("variable, why", [("y_String", "String"), ("y_Binary", "Binary")])  # (Int64 is recorded)
def test_recording_what_rows_cannot_hold_is_refused_by_name(fmi3_feedthrough_fmu, tmp_path, variable, why):
    code, err, columns = master(fmi3_feedthrough_fmu, tmp_path, "--record", variable)
    assert code == 2 and f"Feedthrough3.{variable}" in err and why in err and not columns, err


def test_the_ball_equals_fmpy_and_its_parabolas(fmi3_bouncing_ball_fmu, tmp_path):
    code, err, columns = master(fmi3_bouncing_ball_fmu, tmp_path)
    assert code == 0, err
    same_rows(columns, fmpy_rows(fmi3_bouncing_ball_fmu, output_interval=0.01), "BouncingBall3",
              ("h", "v", "bounces"), atol=1e-12)
    impacts = ball_impacts(until=3.0)
    for t, h, v in zip(*(numbers(columns[c]) for c in ("time", "BouncingBall3.h", "BouncingBall3.v"))):
        if min(abs(t - x) for x in impacts) > 1e-9:
            e_h, e_v, _ = ball(t)
            assert abs(h - e_h) < 1e-12 and abs(v - e_v) < 1e-12, t


def test_the_resource_gain_reaches_the_master(fmi3_resource_fmu, tmp_path):
    code, err, columns = master(fmi3_resource_fmu, tmp_path, "--set", "u=-4", "--record", "y", "gain")
    assert code == 0, err
    same_rows(columns, fmpy_rows(fmi3_resource_fmu, output_interval=0.1, start_values={"u": -4.0},
                                 output=["y", "gain"]), "Resource3", ("y", "gain"))
    assert set(numbers(columns["Resource3.y"])) == {-10.0} and set(numbers(columns["Resource3.gain"])) == {2.5}


def test_the_array_model_is_refused_by_name(fmi3_state_space_fmu, tmp_path):
    code, err, columns = master(fmi3_state_space_fmu, tmp_path, "--record", "x")
    assert code == 2 and "StateSpace3.x is an array (dimensions [2])" in err and not columns, err


def test_the_clocked_fmus_run_alone(fmi3_clocked_fmu, fmi3_supervisor_fmu, tmp_path):
    """(Clock connections between them: tests/master/test_fmi3_clock_connections.py.) Alone, on their default
    experiments: Clocked3 ticks every 0.1 s on its 0.05 s step (the row at t shows the ticks before t); Supervisor3's
    output clock fires at k * 0.35 s, its count following floor(t / 0.35)."""
    code, err, columns = master(fmi3_clocked_fmu, tmp_path)
    t = numbers(columns["time"])
    assert code == 0 and numbers(columns["Clocked3.ticks"], int) == [0] + [math.ceil(x / 0.1 - 1e-9) for x in t[1:]], err
    code, err, columns = master(fmi3_supervisor_fmu, tmp_path)
    t = numbers(columns["time"])
    assert code == 0 and numbers(columns["Supervisor3.count"], int) == [math.floor(x / 0.35 + 1e-9) for x in t], err


# ---------------------------------------------------------------- failures

def test_a_terminate_request_keeps_the_rows_of_fmpy(fmi3_failing_fmu, tmp_path):
    code, err, columns = master(fmi3_failing_fmu, tmp_path, "--set", "t2=0.3")
    assert code == 0 and "Failing3 asked to terminate the simulation at t = 0.30000000000000004 s" in err, err
    reference = fmpy_rows(fmi3_failing_fmu, output_interval=0.1, start_values={"t2": 0.3})
    same_rows(columns, reference, "Failing3", ("y", "steps"), atol=1e-15)
    assert len(columns["time"]) == 4


@pytest.mark.parametrize("failure, status", [(1, "Discard"), (2, "Error"), (3, "Fatal")])
@pytest.mark.parametrize("retries", ["0", "3"])
def test_a_failed_step_ends_the_run_with_the_rows_and_one_line(fmi3_failing_fmu, tmp_path, failure, status,
                                                               retries):
    code, err, columns = master(fmi3_failing_fmu, tmp_path, "--set", f"failure={failure}",
                                "--discard-retries", retries)
    assert code == 1, err
    failure_lines = [line for line in err.splitlines() if line.startswith("phd-cosim simulate: Failing3:")]
    assert len(failure_lines) == 1, err
    assert f"Failing3: fmi3DoStep returned {status} at t = 0.5 s" in failure_lines[0]
    assert "called after fmi3Fatal" not in err  # the FMU aborts the master on any call after Fatal
    times = numbers(columns["time"])
    assert np.allclose(times, [0.1 * k for k in range(6)], rtol=0, atol=1e-12)
    assert np.allclose(numbers(columns["Failing3.y"]), times, rtol=0, atol=1e-15)
    assert numbers(columns["Failing3.steps"], int) == list(range(6))


def test_a_bad_failure_mode_is_refused_at_initialization(fmi3_failing_fmu, tmp_path):
    code, err, _ = master(fmi3_failing_fmu, tmp_path, "--set", "failure=7")
    assert code != 0 and "failure = 7 is not 0, 1, 2 or 3" in err, err


@pytest.mark.parametrize("kind, lines", [
    ("clocked", ["FMI 3.0 CoSimulation", "hasEventMode",
                 "tick (input; intervalVariability = constant, intervalDecimal = 0.1, shiftDecimal = 0.0), "
                 "clocks u, y, ticks", "alarm (input; intervalVariability = triggered), clocks alarms, t_alarm"]),
    ("supervisor", ["mightReturnEarlyFromDoStep", "alarm (output; intervalVariability = triggered), clocks count",
                    "event indicators 1"]),
    ("bouncing_ball", ["hasEventMode, mightReturnEarlyFromDoStep", "event indicators 1"]),
])
def test_info_shows_the_capabilities_and_clocks_the_builder_declared(request, kind, lines):
    run = cli("info", request.getfixturevalue(f"fmi3_{kind}_fmu").path)
    assert run.returncode == 0, run.stderr
    assert all(line in run.stdout for line in lines), run.stdout
