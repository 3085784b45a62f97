"""A PreparedSystem (cosim.master.prepared_run) runs one system shape again and again with other start values and
signal functions, keeping its instances (reset), its Coupling and its compiled loop: each run's rows equal those
of a fresh simulate() of the same system bit for bit (native and pythonfmu T.4 loops, other values and a failing
run in between). Every rule of simulate holds: keep before the end, a failing run's instances are never run again,
a hung end is one stuck() line with the rows kept, a timeout stops the run within a step."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master import instance_end
from cosim.master.execution import PartialResultError, RunTimeout, SimulationConfig, simulate
from cosim.master.prepared_run import PreparedSystem, time_spent
from cosim.master.signals import Step
from cosim.master.system import Component, System
from cosim.platform import instance_pool

PHD = {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PD = {"law": 2, "k": 30.0, "b": 1.83, "wc": 120.0}
PLANT = {"J": 0.187, "enc_res": 4.79e-5, "noise_std": 2e-5, "seed": 1}
CONFIG = SimulationConfig(stop_time=0.2, step=1e-3, progress=False)
FRESH = replace(CONFIG, reuse_instances=False)
RUNS = [  # (controller values, plant values, step time, target); J = 0 fails leaving initialization
    (PHD, PLANT, 0.05, 1.0), (PD, {**PLANT, "J": 0.5, "seed": 3}, 0.02, -0.5), (PHD, {**PLANT, "J": 0.0}, 0.05, 1.0),
    (PHD, PLANT, 0.05, 1.0), (PD, {**PLANT, "noise_std": 0.0}, 0.1, 2.0), (PHD, PLANT, 0.05, 1.0)]


@pytest.fixture(autouse=True)
def empty_pool(monkeypatch):
    monkeypatch.delenv(instance_pool.TRUST_ENV, raising=False)
    instance_pool.free_pooled_instances()
    yield
    instance_pool.free_pooled_instances()


def system_of(controller, plant, ctrl, plant_values, step_time, target):
    return standard_closed_loop(controller.path, plant.path, ctrl, plant_values,
                                signals={"ctrl.q_des": Step(step_time, after=target)})


def fresh_run(system):
    try:
        return simulate(system, FRESH)
    except PartialResultError as error:
        return error


@pytest.mark.parametrize("twin", ["native", "python"])
def test_prepared_runs_equal_fresh_simulate_runs(twin, twin_fmus):
    controller, plant = twin_fmus
    systems = [system_of(controller, plant, *run) for run in RUNS]
    expected = [fresh_run(s) for s in systems]
    assert isinstance(expected[2], PartialResultError) and "fmi2ExitInitializationMode" in str(expected[2])
    prepared = PreparedSystem(systems[0], CONFIG)
    held = []
    try:
        for system, fresh in zip(systems, expected):
            values = {c.name: c.start_values for c in system.components}
            if isinstance(fresh, PartialResultError):
                with pytest.raises(PartialResultError) as failed:
                    prepared.run(start_values=values, signals=system.signals)
                assert str(failed.value) == str(fresh)
                assert prepared._slaves == []  # none of a failed run's instances runs again
                continue
            result = prepared.run(start_values=values, signals=system.signals)
            assert result.dtype == fresh.dtype and result.tobytes() == fresh.tobytes()
            held.append(tuple(prepared._slaves))
    finally:
        prepared.close()
    assert held[0] == held[1] != held[2] == held[3] == held[4]  # reused, fresh after the failure, reused again


def test_a_skipped_reset_shows(controller_native_fmu, plant_native_fmu, monkeypatch):
    from cosim.master.fmi.fmi2_cs import FmuSlave

    """The first run sets q0, which the second leaves at its start value: without the reset it keeps 0.3."""
    first = system_of(controller_native_fmu, plant_native_fmu, PD, {**PLANT, "q0": 0.3}, 0.02, -0.5)
    second = system_of(controller_native_fmu, plant_native_fmu, *RUNS[0])
    fresh = simulate(second, FRESH)
    monkeypatch.setattr(FmuSlave, "_reset", lambda self: True)
    prepared = PreparedSystem(first, CONFIG)
    try:
        prepared.run()
        stale = prepared.run(start_values={c.name: c.start_values for c in second.components},
                             signals=second.signals)
    finally:
        prepared.close()
    assert stale.tobytes() != fresh.tobytes()


def test_keep_runs_before_the_end_and_phases_are_counted(controller_native_fmu, plant_native_fmu):
    system = system_of(controller_native_fmu, plant_native_fmu, *RUNS[0])
    prepared = PreparedSystem(system, CONFIG)
    seen = []
    time_spent(clear=True)
    try:
        for _ in range(3):
            prepared.run(keep=lambda rows, error: seen.append(
                (len(rows), error, [s.initialized for s in prepared._slaves])))
    finally:
        prepared.close()
    assert seen == [(201, None, [True, True])] * 3  # the instances had not ended yet
    spent = time_spent()
    assert spent["runs"] == 3 and all(spent[phase] > 0 for phase in ("initialize", "step", "record", "keep", "end"))


def end_system(fmu, mode: int) -> System:
    return System(components=(Component("e", fmu.path, {"end_mode": mode}),), record=("e.y",))


def test_a_hung_end_is_one_stuck_line_the_rows_kept_and_the_next_run_fresh(end_fmu, monkeypatch):
    monkeypatch.setenv(instance_pool.TRUST_ENV, "EndFmu")  # reset and reused: the end is terminate + reset
    monkeypatch.setenv(instance_end.ENV, "0.5")
    prepared = PreparedSystem(end_system(end_fmu, 0), CONFIG)
    try:
        prepared.run()
        first = tuple(prepared._slaves)
        kept = []
        hung = prepared.run(start_values={"e": {"end_mode": 2}}, keep=lambda rows, error: kept.append(len(rows)))
        assert kept == [201] and len(hung) == 201
        assert instance_end.stuck()[-1] == ("component 'e' did not return from fmi2Terminate within 0.5 s "
                                            f"({instance_end.ENV} sets the wait)")
        assert prepared._slaves == []
        again = prepared.run(start_values={"e": {"end_mode": 0}})
        np.testing.assert_array_equal(again["e.y"], hung["e.y"])
        assert tuple(prepared._slaves) != first
    finally:
        prepared.close()


def test_a_timeout_stops_a_prepared_run_within_a_step(controller_native_fmu, plant_native_fmu):
    system = system_of(controller_native_fmu, plant_native_fmu, *RUNS[0])
    prepared = PreparedSystem(system, replace(CONFIG, stop_time=3600.0, timeout=0.3))
    try:
        with pytest.raises(RunTimeout, match="wall-clock limit of 0.3 s") as stopped:
            prepared.run()
        assert 0 < len(stopped.value.result) < 3600_001
        assert prepared._slaves == []
    finally:
        prepared.close()


def test_other_signal_inputs_are_refused(controller_native_fmu, plant_native_fmu):
    prepared = PreparedSystem(system_of(controller_native_fmu, plant_native_fmu, *RUNS[0]), CONFIG)
    with pytest.raises(ValueError, match=r"^signals on no input: this prepared system drives ctrl.q_des"):
        prepared.run(signals={})
