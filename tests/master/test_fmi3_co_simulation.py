"""The master runs FMI 3.0 co-simulation FMUs without clocks (cosim.master.fmi.fmi3_cs): the plain FMI 3.0 twins
give the FMI 2.0 twins' closed loops bit for bit (standard loop with each algorithm, FMI 2.0 and 3.0 mixed,
T.1-T.4), a terminate request (terminateSimulation) ends the run with the rows FMI 2.0's fmi2Terminated gives, an
Error names the FMU, the FMI 3.0 function and the time, states save, restore and serialize, and the clocked
controller, a model-exchange request of a co-simulation-only FMU and arrays are refused by name."""
from __future__ import annotations

import dataclasses

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import cosim.master.fmi as fmi
from cosim.errors import ConfigurationError, SimulationError
from cosim.experiments.loader import bundled_scenarios
from cosim.experiments.run import run_scenario
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.fmi.fmi3_cs import FmuSlave3
from cosim.master.signals import FromCallable, Step
from cosim.master.start_values import OptionText, StartValueError, check_system
from tests.models.test_native_closed_loops_are_bit_identical import differences
from tests.support.fmi3_fixtures import controller_clocked_fmu, controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401

pytestmark = pytest.mark.gcc
PD = {"law": 2, "k": 30.0, "b": 1.83}
RECORD = ("plant.q", "plant.qd", "plant.tau_act", "ctrl.tau")


def loop(controller, plant, ctrl=PD, signals=None, record=RECORD):
    return standard_closed_loop(controller.path, plant.path, ctrl, {"J": 0.187}, record,
                                signals=signals if signals is not None else {"ctrl.q_des": Step(0.0, 1.0)})


def run(system, **config) -> np.ndarray:
    return simulate(system, SimulationConfig(**{"stop_time": 0.5, "step": 0.001, "progress": False, **config}))


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and len(a) == len(b) and all(a[n].tobytes() == b[n].tobytes() for n in a.dtype.names)


def test_a_plain_fmi3_fmu_gets_the_fmi3_adapter(controller_fmi3_fmu):
    instance = fmi.instantiate("ctrl", controller_fmi3_fmu.path, reuse=False)
    try:
        calls = instance.native_calls()  # FMI 3.0's functions for the compiled loop, their outputs in `outcome`
        assert isinstance(instance, FmuSlave3) and calls.abi == 3 and calls.get_boolean == 0
        assert all(isinstance(a, int) and a for a in (*calls[:5], calls.step_out))
        tau, law = instance.variable("tau", "output"), instance.variable("law")
        assert (tau.type, tau.storage, law.type, law.storage) == ("Real", "Float64", "Integer", "Int32")
        assert instance.can_save_state and instance.can_vary_step and not instance.can_reset
        assert instance.direct_dependencies(False) == {"tau": set()}
    finally:
        instance.free()
        instance.free()  # safe twice


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-exchange-after-step"])
def test_the_standard_loop_with_fmi3_twins_equals_the_fmi2_twins_bit_for_bit(
        controller_native_fmu, plant_native_fmu, controller_fmi3_fmu, plant_fmi3_fmu, algorithm):
    reference = run(loop(controller_native_fmu, plant_native_fmu), algorithm=algorithm, loop="python")
    assert reference["ctrl.tau"].max() > 1.0 and abs(reference["plant.q"][-1] - 1.0) < 0.2  # a real step response
    for controller, plant in ((controller_fmi3_fmu, plant_fmi3_fmu), (controller_fmi3_fmu, plant_native_fmu),
                              (controller_native_fmu, plant_fmi3_fmu)):  # FMI 3.0 alone, and mixed with FMI 2.0
        assert same_bits(run(loop(controller, plant), algorithm=algorithm), reference)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-exchange-after-step"])
def test_the_compiled_loop_runs_fmi3_components_with_the_python_loops_rows(
        controller_native_fmu, plant_native_fmu, controller_fmi3_fmu, plant_fmi3_fmu, algorithm, monkeypatch):
    pytest.importorskip("numba")
    import cosim.master.compiled_loop as compiled_loop

    chosen = []
    real_choose = compiled_loop.choose
    monkeypatch.setattr("cosim.master.execution.choose_loop",
                        lambda *a, **k: chosen.append(real_choose(*a, **k)) or chosen[-1])
    python = run(loop(controller_native_fmu, plant_native_fmu), algorithm=algorithm, loop="python")
    for controller, plant in ((controller_fmi3_fmu, plant_fmi3_fmu), (controller_fmi3_fmu, plant_native_fmu)):
        chosen.clear()
        compiled = run(loop(controller, plant), algorithm=algorithm, loop="compiled")
        assert isinstance(chosen[0], compiled_loop.CompiledLoop)  # the kernel ran the FMI 3.0 calls
        assert same_bits(compiled, python)


def test_one_bit_off_is_seen(controller_native_fmu, plant_native_fmu):
    a = run(loop(controller_native_fmu, plant_native_fmu))
    b = a.copy()
    b["ctrl.tau"][7] = np.nextafter(b["ctrl.tau"][7], math.inf)
    assert not same_bits(a, b)


# (bundled scenario file, index of its case): T.1, T.2, T.3 and T.4
CASES = [("t1_t3_steps.yaml", 0), ("t1_t3_steps.yaml", 1), ("t1_t3_steps.yaml", 2), ("t4_hardware_steps.yaml", 0)]


def case_of(name: str, index: int, folder) -> Path:
    """A copy of the bundled scenario file `name` with only its case number `index` (its name in the file name)."""
    source = next(p for p in bundled_scenarios() if p.name == name)
    data = yaml.safe_load(source.read_text())
    data["cases"] = data["cases"][index:index + 1]
    assert data["cases"], f"{name} has no case {index}"
    path = folder / f"{data['cases'][0]['name']}_{name}"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("name, index", CASES, ids=["T.1", "T.2", "T.3", "T.4"])
def test_t1_to_t4_with_the_fmi3_twins_equal_the_fmi2_twins(tmp_path, controller_native_fmu, plant_native_fmu,
                                                           controller_fmi3_fmu, plant_fmi3_fmu, name, index):
    path = case_of(name, index, tmp_path)
    fmi2 = run_scenario(path, {"controller": str(controller_native_fmu.path), "plant": str(plant_native_fmu.path)})
    fmi3 = run_scenario(path, {"controller": str(controller_fmi3_fmu.path), "plant": str(plant_fmi3_fmu.path)})
    assert fmi2["traces"] and differences(fmi3, fmi2) == []


@pytest.mark.slow
@pytest.mark.parametrize("name, index", CASES, ids=["T.1", "T.2", "T.3", "T.4"])
def test_t1_to_t4_with_the_clocked_controller_equal_the_fmi2_twins(tmp_path, controller_native_fmu, plant_native_fmu,
                                                                   controller_clocked_fmu, plant_fmi3_fmu, name, index):
    """The clock's period set to the scenario's step, the FMI 2.0 controller's sample period (T.1: 0.2 ms)."""
    path = case_of(name, index, tmp_path)
    fmi2 = run_scenario(path, {"controller": str(controller_native_fmu.path), "plant": str(plant_native_fmu.path)})
    data = yaml.safe_load(path.read_text())
    data["controller"] = {**(data.get("controller") or {}), "sample_period": data["simulation"]["step"]}
    clocked_path = tmp_path / "clocked" / name
    clocked_path.parent.mkdir()
    clocked_path.write_text(yaml.safe_dump(data))
    clocked = run_scenario(clocked_path, {"controller": str(controller_clocked_fmu.path),
                                          "plant": str(plant_fmi3_fmu.path)})
    assert fmi2["traces"] and differences({**clocked, "source": None}, {**fmi2, "source": None}) == []


@pytest.mark.parametrize("which", ["python", "compiled"])
def test_terminate_simulation_ends_the_run_as_fmi2_terminated_does(
        controller_native_fmu, plant_native_fmu, controller_fmi3_fmu, plant_fmi3_fmu, which):
    """A non-finite input makes the twins discard the step from 0.05 s asking to terminate (FMI 2.0:
    fmi2Terminated, FMI 3.0: terminateSimulation, lastSuccessfulTime = 0.05 s): the rows to 0.05 s are the
    result, equal for both versions."""
    nan_from = {"ctrl.q_des": FromCallable(lambda t: math.nan if t >= 0.05 - 1e-12 else 1.0)}
    if which == "compiled":
        pytest.importorskip("numba")
    fmi2 = run(loop(controller_native_fmu, plant_native_fmu, signals=nan_from), loop="python")
    fmi3 = run(loop(controller_fmi3_fmu, plant_fmi3_fmu, signals=nan_from), loop=which)
    assert len(fmi2) == 51 and fmi2["time"][-1] == 0.05 and same_bits(fmi3, fmi2)
    (event,) = fmi3.events
    assert event == fmi2.events[0] and event["time"] == 0.05 and event["component"] == "ctrl"
    assert "q_des = nan is not finite" in event["message"]


def test_an_error_names_the_fmu_the_fmi3_function_and_the_time(controller_fmi3_fmu, plant_fmi3_fmu):
    with pytest.raises(SimulationError) as raised:
        run(loop(controller_fmi3_fmu, plant_fmi3_fmu, ctrl={"law": 7}))
    assert str(raised.value).splitlines()[0] == (
        "ctrl: fmi3ExitInitializationMode returned Error at t = 0.0 s: ctrl: parameter law = 7 is not allowed; it "
        "must be 1 (PHD), 2 (PD) or 3 (hysteretic)")


def test_states_save_restore_and_serialize_across_steps(plant_fmi3_fmu):
    plant = fmi.instantiate("plant", plant_fmi3_fmu.path)
    try:
        plant.set_start_values({"J": 0.187})
        plant.enter_initialization(0.0)
        plant.exit_initialization()
        torque, q = plant.reals_in(["tau_cmd"]), plant.reals_out(["q", "qd"])
        torque.set([2.0])
        for n in range(10):
            plant.do_step(n * 0.001, 0.001)
        state = plant.get_state()
        data = plant.serialize_state(state)
        for n in range(10, 20):
            plant.do_step(n * 0.001, 0.001)
        after = list(q.get()[:2])
        assert after[0] > 0.0
        plant.set_state(state)
        for n in range(10, 20):
            plant.do_step(n * 0.001, 0.001)
        assert list(q.get()[:2]) == after
        copy = plant.deserialize_state(data)
        plant.set_state(copy)
        for n in range(10, 20):
            plant.do_step(n * 0.001, 0.001)
        assert list(q.get()[:2]) == after
        plant.free_state(state)
        plant.free_state(copy)
    finally:
        plant.free()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-exchange-after-step"])
def test_the_clocked_controller_with_its_clock_at_the_step_equals_the_fmi2_controller(
        controller_native_fmu, plant_native_fmu, controller_clocked_fmu, plant_fmi3_fmu, algorithm):
    reference = run(loop(controller_native_fmu, plant_native_fmu), algorithm=algorithm, loop="python")
    for plant in (plant_native_fmu, plant_fmi3_fmu):
        assert same_bits(run(loop(controller_clocked_fmu, plant), algorithm=algorithm, loop="compiled"), reference)


def test_a_2_ms_clock_on_a_1_ms_step_equals_the_fmi2_controller_stepping_every_2_ms(
        controller_native_fmu, plant_native_fmu, controller_clocked_fmu):
    from dataclasses import replace

    fmi2 = loop(controller_native_fmu, plant_native_fmu)
    fmi2 = replace(fmi2, components=(replace(fmi2.components[0], step_multiple=2), *fmi2.components[1:]))
    reference = run(fmi2)
    clocked = run(loop(controller_clocked_fmu, plant_native_fmu, ctrl={**PD, "sample_period": 0.002}))
    assert same_bits(clocked, reference)
    assert not same_bits(clocked, run(loop(controller_native_fmu, plant_native_fmu)))  # 2 ms is not 1 ms


@pytest.mark.parametrize("period, shift", [(0.001, 0.0), (0.003, 0.002)])
def test_the_master_equals_an_independent_clocked_loop(controller_clocked_fmu, plant_native_fmu, period, shift):
    """tests/support/clocked_loop.py ticks the clock on FMPy's low-level API (not the master), here with a shift."""
    from tests.support.clocked_loop import clocked_closed_loop

    ctrl = {**PD, "sample_period": period, "sample_shift": shift, "q_des": 1.0}
    theirs = clocked_closed_loop(str(controller_clocked_fmu.path), str(plant_native_fmu.path), ctrl, {"J": 0.187},
                                 0.2, 0.001)
    ours = run(loop(controller_clocked_fmu, plant_native_fmu, ctrl=ctrl, signals={},
                    record=("plant.q", "plant.qd", "ctrl.tau")), stop_time=0.2)
    assert len(ours) == len(theirs) and ours["ctrl.tau"].max() > 1.0
    for k, name in enumerate(("time", "plant.q", "plant.qd", "ctrl.tau")):
        assert ours[name].tobytes() == np.ascontiguousarray(theirs[:, k]).tobytes(), name


@pytest.mark.parametrize("start, ticks", [({"sample_period": 0.0015}, lambda k: 1.5e-3 * k),
                                          ({"sample_shift": 0.0005}, lambda k: 0.5e-3 + 1e-3 * k)])
def test_a_tick_between_communication_points_splits_the_step(controller_clocked_fmu, plant_native_fmu, start, ticks):
    # both FMUs take variable steps: each macro step is split at the ticks inside it (cosim.master.event_points),
    # so the held torque changes from row n-1 to row n exactly when a tick lies in [t_{n-1}, t_n) (the plant moves)
    r = run(loop(controller_clocked_fmu, plant_native_fmu, ctrl={**PD, **start, "q_des": 1.0}, signals={}),
            stop_time=0.05)
    t = r["time"]
    tick_times = [ticks(k) for k in range(60) if ticks(k) < 0.05 - 1e-12]
    moved = int(np.argmax(r["plant.q"] != 0))  # before the plant moves, a tick computes the same torque again
    assert 0 < moved <= 3
    expected = [any(t[n - 1] - 1e-12 <= tick < t[n] - 1e-12 for tick in tick_times) for n in range(moved, len(t))]
    changed = list(np.diff(r["ctrl.tau"][moved - 1:]) != 0)
    assert changed == expected and (not all(expected) or "sample_shift" in start)  # 1.5 ms: rows without a tick


@pytest.mark.parametrize("start, says", [({"sample_period": 0.0015}, "interval 0.0015 s and shift 0.0 s"),
                                         ({"sample_shift": 0.0005}, "interval 0.001 s and shift 0.0005 s")])
def test_a_tick_between_communication_points_that_cannot_be_split_is_a_named_error_before_any_step(
        controller_clocked_fmu, plant_native_fmu, start, says):
    system = loop(controller_clocked_fmu, plant_native_fmu, ctrl={**PD, **start})
    plant = system.components[1]
    system = dataclasses.replace(system, components=(system.components[0], dataclasses.replace(plant, step_multiple=2)))
    with pytest.raises(ConfigurationError) as raised:  # the interval is read in Initialization Mode: no row yet
        run(system)
    assert str(raised.value) == (
        f"ctrl: clock sample has {says}, not whole numbers of the step 0.001 s, so it ticks between communication "
        "points; the master splits a step at such a tick only when every FMU can take variable steps in a "
        "single-rate system, and plant steps every 2 macro steps (step_multiple 2)")


def test_model_exchange_of_a_co_simulation_only_fmi3_fmu_is_refused_by_name(controller_fmi3_fmu):
    """(FMI 3.0 model exchange runs: tests/master/test_fmi3_model_exchange*.py.)"""
    with pytest.raises(ConfigurationError, match="has no model-exchange interface \\(it is co-simulation only\\)"):
        fmi.instantiate("ctrl", controller_fmi3_fmu.path, interface="model-exchange")


def test_start_values_are_checked_by_their_fmi3_type(controller_fmi3_fmu, plant_fmi3_fmu):
    def checked(ctrl: dict):
        return check_system(loop(controller_fmi3_fmu, plant_fmi3_fmu, ctrl=ctrl)).components[0].start_values

    assert checked({"law": OptionText("3"), "k": OptionText("12.5")}) == {"law": 3, "k": 12.5}
    with pytest.raises(StartValueError, match=r"ctrl.law = 2147483648 is not allowed; an Integer must lie in the "
                                              r"32-bit range"):
        checked({"law": 2**31})
    with pytest.raises(StartValueError, match="ctrl.k = 'fast' is not allowed; it is a Real and needs a finite number"):
        checked({"k": OptionText("fast")})


def test_prepared_runs_of_fmi3_twins_equal_fresh_runs(controller_fmi3_fmu, plant_fmi3_fmu):
    """FMI 3.0 instances are not reset for another run (recycle frees them): each prepared run instantiates
    again and gives a fresh run's rows, a failing run in between included."""
    from cosim.master.execution import PartialResultError
    from cosim.master.prepared_run import PreparedSystem

    config = SimulationConfig(stop_time=0.1, step=0.001, progress=False)
    values = [(PD, {"J": 0.187}), ({"law": 7}, {"J": 0.187}), ({**PD, "k": 12.0}, {"J": 0.5}), (PD, {"J": 0.187})]
    systems = [standard_closed_loop(controller_fmi3_fmu.path, plant_fmi3_fmu.path, c, p, RECORD,
                                    signals={"ctrl.q_des": Step(0.01, 1.0)}) for c, p in values]
    prepared = PreparedSystem(systems[0], config)
    try:
        for system in systems:
            start = {c.name: c.start_values for c in system.components}
            try:
                fresh = simulate(system, config)
            except PartialResultError as error:
                with pytest.raises(PartialResultError) as failed:
                    prepared.run(start_values=start, signals=system.signals)
                assert str(failed.value) == str(error) and "fmi3ExitInitializationMode" in str(error)
                continue
            assert same_bits(prepared.run(start_values=start, signals=system.signals), fresh)
    finally:
        prepared.close()


def test_clocked_states_restore_the_next_tick_and_retries_change_nothing(controller_native_fmu, plant_native_fmu,
                                                                        controller_clocked_fmu):
    reference = run(loop(controller_native_fmu, plant_native_fmu))
    assert same_bits(run(loop(controller_clocked_fmu, plant_native_fmu), discard_retries=2), reference)
    ctrl = fmi.instantiate("ctrl", controller_clocked_fmu.path)
    try:
        ctrl.enter_initialization(0.0)
        ctrl.set_start_values({**PD, "sample_period": 0.002, "q_des": 1.0})
        ctrl.exit_initialization()
        q, tau = ctrl.reals_in(["q"]), ctrl.reals_out(["tau"])

        def steps(first: int, last: int) -> list[float]:
            taus = []
            for n in range(first, last):
                q.set([0.01 * n])  # held, sent at the ticks (even n)
                ctrl.do_step(n * 0.001, 0.001)
                taus.append(tau.get()[0])
            return taus

        steps(0, 3)
        state = ctrl.get_state()  # between ticks: the next one is at n = 4
        after = steps(3, 9)
        assert after[0] != after[1] == after[2] != after[3]  # ticks at n = 4 and 6, held at n = 3 and 5
        ctrl.set_state(state)
        assert steps(3, 9) == after
        ctrl.free_state(state)
    finally:
        ctrl.free()
