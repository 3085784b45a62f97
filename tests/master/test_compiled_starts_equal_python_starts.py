"""A prepared run of this project's native twins starts in compiled code (cosim.master.compiled_start): the same
calls in the same order as the Python start, so its rows equal those of a fresh simulate() bit for bit, with other
values, a signal at the start time and a failing start in between. The path is taken (counted), a start that
drops one value shows in the rows (the comparison can fail), and what cannot go that way (pythonfmu FMUs, an
algorithm that leaves initialization together, a start value that is not a number) starts through Python."""
from __future__ import annotations

from dataclasses import replace

import pytest

from cosim.master import prepared_run
from cosim.master.compiled_start import CompiledStart
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.prepared_run import PreparedSystem
from cosim.master.signals import Step
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.platform import instance_pool

pytestmark = pytest.mark.timeout(300)

PHD = {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PD = {"law": 2, "k": 30.0, "b": 1.83, "wc": 120.0}
PLANT = {"J": 0.187, "enc_res": 4.79e-5, "noise_std": 2e-5, "seed": 1, "sea_delay": 0.0013}
CONFIG = SimulationConfig(stop_time=0.1, step=1e-3, progress=False, loop="compiled")
FRESH = replace(CONFIG, reuse_instances=False)
RUNS = [  # (controller values, plant values, signal on q_des); J = 0 fails leaving initialization
    (PHD, PLANT, Step(0.05, after=1.0)), (PD, {**PLANT, "J": 0.5, "seed": 3}, Step(0.0, after=-0.5)),
    (PHD, {**PLANT, "J": 0.0}, Step(0.05, after=1.0)), (PHD, {**PLANT, "sea_wn": 0.0}, Step(0.02, after=2.0)),
    (PD, {**PLANT, "noise_std": 0.0, "q0": 0.3}, Step(0.05, after=1.0))]


@pytest.fixture(autouse=True)
def empty_pool(monkeypatch):
    monkeypatch.delenv(instance_pool.TRUST_ENV, raising=False)
    monkeypatch.delenv(prepared_run.COMPILED_STARTS_ENV, raising=False)
    instance_pool.free_pooled_instances()
    yield
    instance_pool.free_pooled_instances()


def systems(controller, plant):
    return [standard_closed_loop(controller.path, plant.path, ctrl, plant_values, signals={"ctrl.q_des": signal})
            for ctrl, plant_values, signal in RUNS]


def fresh(system, config=FRESH):
    try:
        return simulate(system, config)
    except PartialResultError as error:
        return error


def prepared_results(prepared, runs):
    out = []
    for system in runs:
        try:
            out.append(prepared.run(start_values={c.name: c.start_values for c in system.components},
                                    signals=system.signals))
        except PartialResultError as error:
            out.append(error)
    return out


def same(a, b) -> bool:
    if isinstance(a, PartialResultError) or isinstance(b, PartialResultError):
        return type(a) is type(b) and str(a) == str(b)
    return a.dtype == b.dtype and a.tobytes() == b.tobytes()


def test_compiled_starts_equal_fresh_runs_bit_for_bit(controller_native_fmu, plant_native_fmu):
    runs = systems(controller_native_fmu, plant_native_fmu)
    expected = [fresh(s) for s in runs]
    assert isinstance(expected[2], PartialResultError) and "fmi2ExitInitializationMode" in str(expected[2])
    before = prepared_run.COMPILED_STARTS[0]
    prepared = PreparedSystem(runs[0], CONFIG)
    try:
        got = prepared_results(prepared, runs + runs)
    finally:
        prepared.close()
    assert all(same(g, e) for g, e in zip(got, expected + expected))
    # the first run and the one after the failure start through Python (fresh instances); the failing start
    # began in compiled code and ran again through Python, which named the call
    assert prepared_run.COMPILED_STARTS[0] - before == 10 - 1 - 2 - 2


def test_a_start_that_drops_a_value_shows_in_the_rows(controller_native_fmu, plant_native_fmu, monkeypatch):
    runs = systems(controller_native_fmu, plant_native_fmu)[:2]
    expected = [fresh(s) for s in runs]
    original = CompiledStart._tape

    def drop_last(self, starts):
        tape = original(self, starts)
        lengths = tape[1].copy()
        lengths[-1] -= 1  # the plant's last start value not set
        return (tape[0], lengths, *tape[2:])

    monkeypatch.setattr(CompiledStart, "_tape", drop_last)
    prepared = PreparedSystem(runs[0], CONFIG)
    try:
        got = prepared_results(prepared, [runs[0], runs[1], runs[1]])
    finally:
        prepared.close()
    assert same(got[0], expected[0])  # the Python start
    assert not same(got[1], expected[1])  # the compiled one, one value short: caught


@pytest.mark.parametrize("setting", ["0", "pythonfmu", "jacobi-exchange-after-step", "beyond int32"])
def test_what_cannot_start_compiled_starts_through_python(setting, controller_native_fmu, plant_native_fmu,
                                                          controller_fmu, plant_fmu, monkeypatch):
    controller, plant = (controller_fmu, plant_fmu) if setting == "pythonfmu" else (controller_native_fmu,
                                                                                    plant_native_fmu)
    algorithm = "jacobi-exchange-after-step" if setting == "jacobi-exchange-after-step" else "gauss-seidel"
    if setting == "0":
        monkeypatch.setenv(prepared_run.COMPILED_STARTS_ENV, "0")
    runs = systems(controller, plant)[:2]
    if setting == "beyond int32":  # an Integer the C int cannot hold: the Python path's ctypes call decides
        runs[1] = replace(runs[1], components=tuple(
            replace(c, start_values={**c.start_values, "seed": 2 ** 40}) if c.name == "plant" else c
            for c in runs[1].components))
    expected = [fresh(s, replace(FRESH, algorithm=algorithm)) for s in runs]
    before = prepared_run.COMPILED_STARTS[0]
    prepared = PreparedSystem(runs[0], replace(CONFIG, algorithm=algorithm))
    try:
        got = prepared_results(prepared, runs)
    finally:
        prepared.close()
    assert all(same(g, e) for g, e in zip(got, expected))
    assert prepared_run.COMPILED_STARTS[0] == before


def test_a_typo_in_the_switch_is_one_line_before_any_work(controller_native_fmu, plant_native_fmu, monkeypatch):
    monkeypatch.setenv(prepared_run.COMPILED_STARTS_ENV, "yes")
    prepared = PreparedSystem(systems(controller_native_fmu, plant_native_fmu)[0], CONFIG)
    with pytest.raises(ValueError, match="PHD_COSIM_COMPILED_STARTS = 'yes' is not allowed; use 1 or 0"):
        prepared.run()
    assert prepared._slaves == []
