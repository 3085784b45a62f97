"""The master on FMI 3.0 co-simulation FMUs of other makers' kinds (tests/support/fmi3_fmus.py, H6's C test FMUs),
held to fmpy.simulate_fmu where FMPy runs them and to closed forms where it cannot: the feedthrough of every type
(columns typed as fmpy's, Int64/UInt64 extremes exact; every type connected FMU to FMU, String and Binary
included; a type mismatch refused by name), the stair and the bouncing ball (Event Mode not used), the model that
reads a resource file, the failure FMU (Discard, Error and Fatal named with the FMI 3.0 function and time, no call
after Fatal, terminateSimulation ending the run as fmpy does), arrays refused by name, the clocked FMUs given the Event Mode adapter."""
from __future__ import annotations

import math

import fmpy
import numpy as np
import pytest

import cosim
import cosim.master.fmi as fmi
from cosim.errors import ConfigurationError, SimulationError
from cosim.master.coupling import Coupling
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.start_values import OptionText, StartValueError, check_system
from cosim.master.system import Component, Connection, System
from tests.support.cli_run import cli

pytestmark = pytest.mark.gcc
VALUES = {"Float32": 1.5, "Float64": -2.25, "Int8": -128, "UInt8": 255, "Int16": -32768, "UInt16": 65535,
          "Int32": -2**31, "UInt32": 2**32 - 1, "Int64": -2**63, "UInt64": 2**64 - 1, "Boolean": True,
          "String": "héllo", "Binary": "0a ff 00"}
RECORDED = [t for t in VALUES if t not in ("String", "Binary")]  # fmpy records no String or Binary column


def fmpy_and_master(fmu, start=None) -> tuple[np.ndarray, np.ndarray]:
    step = float(fmpy.read_model_description(str(fmu.path)).defaultExperiment.stepSize)
    theirs = fmpy.simulate_fmu(str(fmu.path), output_interval=step, start_values=start or {})
    return theirs, cosim.simulate(str(fmu.path), start_values=start)


def assert_fmpys_rows(theirs: np.ndarray, ours: np.ndarray, stem: str, exact=(), atol=0.0) -> None:
    """Same columns (ours prefixed with the FMU's stem) of the same dtypes, the same number of rows, times to 1e-12
    (fmpy accumulates t += h, the master computes n*h), `exact` columns bit for bit, the others within atol."""
    assert [n.split(".", 1)[-1] for n in ours.dtype.names] == list(theirs.dtype.names)
    assert [ours.dtype[n] for n in ours.dtype.names] == [theirs.dtype[n] for n in theirs.dtype.names]
    assert len(ours) == len(theirs) and np.allclose(ours["time"], theirs["time"], rtol=0, atol=1e-12)
    for name in theirs.dtype.names[1:]:
        mine = ours[f"{stem}.{name}"]
        if name in exact:
            assert mine.tobytes() == theirs[name].tobytes(), name
        else:
            assert np.allclose(mine, theirs[name], rtol=0, atol=atol), name


def test_the_feedthrough_of_every_type_gives_fmpys_typed_columns(fmi3_feedthrough_fmu):
    start = {f"u_{t}": v for t, v in VALUES.items() if t != "Binary"}
    theirs, ours = fmpy_and_master(fmi3_feedthrough_fmu, start)
    assert_fmpys_rows(theirs, ours, "Feedthrough3", exact=[f"y_{t}" for t in RECORDED])
    assert [ours[f"Feedthrough3.y_{t}"][-1].item() for t in RECORDED] == [VALUES[t] for t in RECORDED]


def test_every_type_is_connected_fmu_to_fmu(fmi3_feedthrough_fmu):
    """a's inputs set to the extremes of each type, a.y_T -> b.u_T: b's outputs are a's inputs (closed form),
    Int64/UInt64 exact in the recorded rows, String and Binary read from b after a pull."""
    path = fmi3_feedthrough_fmu.path
    system = check_system(System(
        components=(Component("a", path, {f"u_{t}": OptionText(str(v)) if t not in ("String", "Binary") else v
                                          for t, v in VALUES.items() if t != "Boolean"} | {"u_Boolean": True}),
                    Component("b", path)),
        connections=tuple(Connection(f"a.y_{t}", f"b.u_{t}") for t in VALUES),
        record=tuple(f"b.y_{t}" for t in RECORDED)))
    r = simulate(system, SimulationConfig(stop_time=0.3, step=0.1, progress=False))
    assert [r[f"b.y_{t}"][-1].item() for t in RECORDED] == [VALUES[t] for t in RECORDED]
    assert r["b.y_Int64"].dtype == np.int64 and r["b.y_UInt64"].dtype == np.uint64
    slaves = [fmi.instantiate(c.name, c.fmu) for c in system.components]
    try:
        slaves[0].set_start_values(system.components[0].start_values)
        for s in slaves:
            s.enter_initialization(0.0)
        coupling = Coupling(System(components=system.components, connections=system.connections), slaves, [])
        coupling.pull(1)
        texts = slaves[1].discretes_out(["y_String"]), slaves[1].discretes_out(["y_Binary"])
        assert texts[0].get() == ["héllo"] and texts[1].get() == [b"\x0a\xff\x00"]
    finally:
        for s in slaves:
            s.free()


@pytest.mark.parametrize("source, target", [("y_Float32", "u_Float64"), ("y_Int8", "u_Int16"),
                                            ("y_Int64", "u_UInt64"), ("y_String", "u_Binary")])
def test_a_connection_of_two_types_is_refused_by_name(fmi3_feedthrough_fmu, source, target):
    path = fmi3_feedthrough_fmu.path
    system = System(components=(Component("a", path), Component("b", path)),
                    connections=(Connection(f"a.{source}", f"b.{target}"),), record=())
    out, inp = source.split("_")[1], target.split("_")[1]
    with pytest.raises(ConfigurationError, match=rf"connection a.{source} -> b.{target}: an? {out} output can only "
                                                 rf"feed an input of the same type, not {inp}"):
        simulate(system, SimulationConfig(stop_time=0.1, step=0.1, progress=False))


@pytest.mark.parametrize("name, value, says", [
    ("u_Int8", 128, "u_Int8 = 128 is not allowed; an Int8 lies in -128 .. 127"),
    ("u_UInt64", -1, "u_UInt64 = -1 is not allowed; a UInt64 lies in 0 .. 18446744073709551615"),
    ("u_UInt8", OptionText("2.5"), "u_UInt8 = 2.5 is not allowed; a UInt8 and needs a whole number"),
    ("u_Binary", OptionText("0g"), "u_Binary = '0g' is not allowed; a Binary needs hex text"),
    ("u_Float32", 1e39, "u_Float32 = 1e+39 is not allowed; a Float32 holds at most"),
])
def test_start_values_out_of_their_types_range_are_refused(fmi3_feedthrough_fmu, name, value, says):
    system = System(components=(Component("a", fmi3_feedthrough_fmu.path, {name: value}),), record=())
    with pytest.raises(StartValueError) as raised:
        check_system(system)
    assert says.replace("a UInt8 and", "it is a UInt8 and") in str(raised.value)


def test_the_stair_and_the_bouncing_ball_give_fmpys_rows(fmi3_stair_fmu, fmi3_bouncing_ball_fmu):
    theirs, ours = fmpy_and_master(fmi3_stair_fmu)
    assert_fmpys_rows(theirs, ours, "Stair3", exact=["y", "counter"])
    assert list(ours["Stair3.counter"]) == [math.floor(round(t / 0.25, 9)) for t in ours["time"]]  # closed form
    theirs, ours = fmpy_and_master(fmi3_bouncing_ball_fmu)
    # the ball integrates from the communication point it is given: fmpy's accumulated t moves it by ulps
    assert_fmpys_rows(theirs, ours, "BouncingBall3", exact=["bounces"], atol=1e-12)
    assert ours["BouncingBall3.bounces"][-1] >= 3


def test_the_resource_file_is_found(fmi3_resource_fmu):
    theirs, ours = fmpy_and_master(fmi3_resource_fmu, {"u": 2.0})
    assert_fmpys_rows(theirs, ours, "Resource3", exact=["y"])
    assert set(ours["Resource3.y"]) == {5.0}  # gain 2.5 read from resources/gain.txt


def failing(fmu, failure: int, **start):
    system = System(components=(Component("f", fmu.path, {"failure": failure, **start}),), record=("f.y", "f.steps"))
    return simulate(system, SimulationConfig(stop_time=1.0, step=0.1, progress=False, discard_retries=2))


@pytest.mark.parametrize("failure, label", [(1, "Discard"), (2, "Error"), (3, "Fatal")])
def test_a_failing_step_names_the_fmu_the_function_and_the_time_with_rows_kept(fmi3_failing_fmu, failure, label):
    with pytest.raises(SimulationError) as raised:
        failing(fmi3_failing_fmu, failure)
    first = str(raised.value).splitlines()[0]
    assert first.startswith(f"f: fmi3DoStep returned {label} at t = 0.5") and "after t1 = 0.5 s" in first, first
    assert list(raised.value.result["f.steps"]) == [0, 1, 2, 3, 4, 5]


@pytest.mark.parametrize("failure, label", [(2, "Error"), (3, "Fatal")])
def test_the_compiled_loop_names_a_failure_as_the_python_loop(fmi3_failing_fmu, failure, label):
    pytest.importorskip("numba")
    errors = []
    for which in ("python", "compiled"):
        system = System(components=(Component("f", fmi3_failing_fmu.path, {"failure": failure}),),
                        record=("f.y", "f.steps"))
        with pytest.raises(SimulationError) as raised:
            simulate(system, SimulationConfig(stop_time=1.0, step=0.1, progress=False, loop=which))
        errors.append((str(raised.value).splitlines()[0], raised.value.result.tobytes()))
    assert errors[0] == errors[1] and errors[0][0].startswith(f"f: fmi3DoStep returned {label} at t = 0.5 s")


def test_the_compiled_loop_ends_at_terminate_simulation_as_the_python_loop(fmi3_failing_fmu):
    pytest.importorskip("numba")
    system = System(components=(Component("f", fmi3_failing_fmu.path, {"t2": 0.75}),), record=("f.y", "f.steps"))
    python, compiled = (simulate(system, SimulationConfig(stop_time=1.0, step=0.1, progress=False, loop=which))
                        for which in ("python", "compiled"))
    assert len(python) == 9 and python.tobytes() == compiled.tobytes() and python.events == compiled.events


def test_no_call_follows_fatal(tmp_path, fmi3_failing_fmu):
    """The failure FMU aborts the process on any call after Fatal: the run ends with exit 1 and one line."""
    done = cli("simulate", fmi3_failing_fmu.path, "--set", "failure=3", "--out", tmp_path / "r.csv")
    assert done.returncode == 1, (done.returncode, done.stderr)
    assert "fmi3DoStep returned Fatal at t = 0.5 s" in done.stderr and "abort" not in done.stderr.lower()


def test_terminate_simulation_ends_the_run_as_fmpy_ends_it(fmi3_failing_fmu):
    theirs, ours = fmpy_and_master(fmi3_failing_fmu, {"t2": 0.75})
    assert_fmpys_rows(theirs, ours, "Failing3", exact=["steps"], atol=1e-15)
    assert len(ours) == 9 and list(ours["Failing3.steps"]) == list(range(9))  # the step to 0.8 s ends the run
    (event,) = ours.events
    assert event["event"] == "terminated" and event["time"] == pytest.approx(0.8) and event["step_start"] == 0.7


def test_arrays_are_refused_by_name(fmi3_state_space_fmu):
    path = fmi3_state_space_fmu.path
    for record in (("s.y",), ("s.y[1]",)):
        with pytest.raises(ConfigurationError, match=r"s\.y(\[1\]: y)? is an array \(dimensions \[2\]\); this master "
                                                     r"connects, records and sets FMI 3.0 scalars only"):
            simulate(System(components=(Component("s", path),), record=record),
                     SimulationConfig(stop_time=0.1, step=0.1, progress=False))
    with pytest.raises(StartValueError, match=r"s.x0 is an array \(dimensions \[2\]\); this master connects, "
                                              "records and sets FMI 3.0 scalars only"):
        check_system(System(components=(Component("s", path, {"x0": 1.0}),), record=()))
    assert cosim.simulate(str(path)).dtype.names == ("time",)  # not recorded by default (fmpy: shaped columns)


@pytest.mark.parametrize("kind", ["clocked", "supervisor"])
def test_triggered_and_output_clocks_get_the_event_mode_adapter(request, kind):
    """(Countdown and changing clocks are refused: tests/master/test_fmi3_clock_connections.py, which runs these.)"""
    instance = fmi.instantiate("c", request.getfixturevalue(f"fmi3_{kind}_fmu").path)
    try:
        assert instance.EVENT_MODE and (instance.triggered if kind == "clocked" else instance.output_clocks)
    finally:
        instance.free()
