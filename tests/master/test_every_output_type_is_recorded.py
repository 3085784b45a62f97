"""Outputs of every FMI 2.0 numeric type are recorded by default, typed as fmpy types them (float64 Real, int32
Integer and Enumeration, bool Boolean), in fmpy's column order, with fmpy's values; both loops give the same
typed array bit for bit; and an FMU that ends the run leaves fmpy's last row, at its fmi2LastSuccessfulTime."""
from __future__ import annotations

import ctypes

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.master.compiled_loop import numba_available
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.system import Component, Connection, System
from tests.support.typed_fmu import COLUMNS, build_typed_fmu, expected

LOOPS = ("python", "compiled")
INPUTS = {"u": 0.25, "n": 5, "b": True}  # start values of the inputs (unconnected: held)


@pytest.fixture(scope="module")
def typed_fmu(tmp_path_factory):
    return build_typed_fmu(tmp_path_factory.mktemp("typed"), "typed_outputs_master")


def run(system: System, loop: str, **config) -> np.ndarray:
    return simulate(system, SimulationConfig(progress=False, loop=loop, **config))


@pytest.mark.parametrize("loop", LOOPS)
def test_the_default_record_is_fmpys_columns_types_and_values(typed_fmu, loop):
    system = System(components=(Component("typed", typed_fmu, INPUTS),))
    ours = run(system, loop, stop_time=2.0, step=0.25)
    reference = simulate_fmu(str(typed_fmu), stop_time=2.0, output_interval=0.25, start_values=INPUTS)
    assert reference.dtype.names == ("time", *COLUMNS)  # fmpy groups by type: Reals, Integers, Booleans
    assert ours.dtype.names == ("time", *(f"typed.{c}" for c in COLUMNS))
    assert [ours.dtype[k] for k in range(len(ours.dtype))] == [reference.dtype[k] for k in range(len(ours.dtype))]
    assert [str(ours.dtype[f"typed.{c}"]) for c in ("y", "count", "mode", "on")] == ["float64", "int32", "int32",
                                                                                    "bool"]
    assert ours.tobytes() == reference.tobytes()  # same bytes: same values in the same types
    for k, row in enumerate(ours):  # and the closed forms
        assert {c: row[f"typed.{c}"].item() for c in COLUMNS} == expected(k, **INPUTS)


def test_both_loops_record_typed_columns_bit_for_bit(typed_fmu, stair_fmu, monkeypatch):
    """A Stair feeding the typed FMU's u, both recorded whole (Integers, Enumerations, Booleans, Reals), every
    3rd step; the Stair ends the run off the grid, at 1.3 s."""
    if not numba_available():
        pytest.skip("numba is not installed")
    import cosim.master.compiled_loop as compiled_loop

    kernel_runs = []
    real_run = compiled_loop.CompiledLoop.run
    monkeypatch.setattr(compiled_loop.CompiledLoop, "run",
                        lambda self, *a, **k: (kernel_runs.append(1), real_run(self, *a, **k))[1])
    system = System(components=(Component("stair", stair_fmu.path, {"stop_time": 1.3, "u": 2.0}),
                                Component("typed", typed_fmu, {"n": -3})),
                    connections=(Connection("stair.y", "typed.u"),))
    python, compiled = (run(system, loop, stop_time=2.0, step=0.1, record_every=3) for loop in LOOPS)
    assert kernel_runs == [1]  # the compiled loop really ran (it records Integers and Booleans itself)
    assert python.dtype == compiled.dtype and python.tobytes() == compiled.tobytes()
    assert python.events == compiled.events and python.events[0]["time"] == 1.3
    assert list(python["time"]) == [0.0, 0.3, 0.6, 0.9, 1.2, 1.3]  # the last row: the Stair's end
    assert python.dtype["stair.counter"] == np.int32 and python.dtype["typed.on"] == np.bool_
    # at 1.3 s the Stair has counted its 13th step; the typed FMU (after it in the order) has not stepped again
    assert python["stair.counter"][-1] == 13 and python["typed.count"][-1] == 3 * 12 - 7 - 3
    assert list(python["typed.on"]) == [False, True, False, True, False, False]


@pytest.mark.parametrize("loop", LOOPS)
@pytest.mark.parametrize("stop_time", [9.0, 8.9], ids=["on_the_grid", "between_points"])
def test_a_terminating_stair_ends_with_fmpys_last_row(stair_fmu, loop, stop_time):
    """Step 0.25 s (exact in binary, so fmpy's accumulated time is the grid too): the step from 8.75 s reaches
    stop_time; fmpy records the values read after the Discard at fmi2LastSuccessfulTime, and so do we."""
    system = System(components=(Component("stair", stair_fmu.path, {"stop_time": stop_time}),))
    ours = run(system, loop, stop_time=10.0, step=0.25)
    reference = simulate_fmu(str(stair_fmu.path), stop_time=10.0, step_size=0.25, output_interval=0.25,
                             start_values={"stop_time": stop_time})
    assert reference["time"][-1] == stop_time and ours["time"][-1] == stop_time
    assert ours.tobytes() == reference.tobytes() and ours.dtype.names[1:] == tuple(
        f"stair.{n}" for n in reference.dtype.names[1:])
    assert ours["stair.counter"][-1] == 36 and ours["stair.counter"][-2] == 35  # the last step counted
    assert ours.events[0]["time"] == stop_time and "last_row" not in ours.events[0]


def test_an_fmu_that_makes_no_progress_adds_no_row_at_an_earlier_time(tmp_path):
    """A plain pythonfmu FMU refusing its step at 0.1 s reports no later time: the rows end at 0.1 s, once."""
    from tests.master.test_terminate_requests_end_runs import STOPPING
    from tests.support.plain_fmus import build_plain_fmu

    fmu = build_plain_fmu(tmp_path / "fmu", "plain_stopping_source_typed", STOPPING)
    r = simulate(System(components=(Component("src", fmu),)), SimulationConfig(stop_time=1.0, step=0.01,
                                                                              progress=False))
    assert r.dtype.names == ("time", "src.x") and len(r) == 11 and r["time"][-1] == 0.1
    assert np.all(np.diff(r["time"]) > 0)


def test_a_record_naming_a_column_twice_is_refused(typed_fmu):
    from cosim.errors import ConfigurationError

    system = System(components=(Component("typed", typed_fmu),), record=("typed.y", "typed.count", "typed.y"))
    with pytest.raises(ConfigurationError, match="recorded variable typed.y is named 2 times"):
        run(system, "python", stop_time=1.0, step=0.5)


GET_INT = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                           ctypes.POINTER(ctypes.c_int))


def test_a_failing_integer_read_gives_the_same_error_and_rows_in_both_loops(stair_fmu, monkeypatch):
    """fmi2GetInteger returns fmi2Error from its 8th call on (a C callback in place of the binary's function,
    called by both loops): the same one-line error, and the 7 rows read before it."""
    if not numba_available():
        pytest.skip("numba is not installed")
    import cosim.master.fmi.fmi2_cs as slave_module

    real_init = slave_module.FmuSlave.__init__
    calls = []

    def failing_init(self, name, fmu_path, *args, **kwargs):
        real_init(self, name, fmu_path, *args, **kwargs)
        get = self.raw_get_integer
        self._failing = GET_INT(lambda c, vr, n, v: 3 if calls.append(1) or len(calls) >= 8 else get(c, vr, n, v))
        self.raw_get_integer = self._failing

    monkeypatch.setattr(slave_module.FmuSlave, "__init__", failing_init)
    system = System(components=(Component("stair", stair_fmu.path),), record=("stair.counter", "stair.y"))
    errors = {}
    for loop in LOOPS:
        calls.clear()
        with pytest.raises(PartialResultError) as caught:
            run(system, loop, stop_time=1.0, step=0.1)
        errors[loop] = caught.value
    assert str(errors["python"]) == "stair: fmi2GetInteger returned Error at t = 0.7 s"
    assert str(errors["compiled"]) == str(errors["python"])
    assert len(errors["python"].result) == 7 and errors["python"].result.dtype["stair.counter"] == np.int32
    assert errors["compiled"].result.tobytes() == errors["python"].result.tobytes()
