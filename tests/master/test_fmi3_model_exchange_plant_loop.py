"""The master runs ArmPlant_fmi3.fmu's FMI 3.0 ModelExchange interface (cosim.master.fmi.fmi3_me): in the closed
loop with the controller as FMI 2.0 or FMI 3.0 co-simulation, T.1 at its three inertias and T.4 hardware-like at
both, first second, the FMI 3.0 ME plant gives the FMI 2.0 ME plant's loop bit for bit with every solver (rk4 at
the plant's own substep, as test_model_exchange_plant_loop.py runs the FMI 2.0 one: then also the CS plant's loop
bit for bit; dopri5 and cvode at rtol 1e-8); alone it follows fmpy.simulate_fmu's ME simulation of the same FMU to
the tolerances; the interface is chosen by the FMI 2.0 rules; failures name the FMU, the FMI 3.0 function and the
time."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from fmpy import simulate_fmu

import cosim.master.fmi as fmi
from cosim import Component, SimulationConfig, Step, System, simulate
from cosim.master.signals import Table
from cosim.errors import ConfigurationError, SimulationError
from cosim.master.execution import PartialResultError
from cosim.master.fmi.fmi3_cs import FmuSlave3
from cosim.master.fmi.fmi3_me import FmuModel3
from tests.master.test_model_exchange_plant_loop import RECORD, SCENARIOS, loop, max_substep, scenario_named
from tests.support.fmi3_fixtures import controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401

pytestmark = [pytest.mark.timeout(900), pytest.mark.gcc]


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return len(a) == len(b) and all(a[n].tobytes() == b[n].tobytes() for n in RECORD)


@pytest.mark.parametrize("name, inertia", SCENARIOS)
def test_the_fmi3_me_plant_loop_equals_the_fmi2_me_plant_loop_bit_for_bit(
        controller_native_fmu, controller_fmi3_fmu, plant_native_fmu, plant_fmi3_fmu, name, inertia):
    scenario = scenario_named(name)
    base = SimulationConfig(stop_time=1.0, step=scenario["simulation"]["step"], progress=False)
    rk4 = replace(base, solver="rk4", rk4_step=max_substep(scenario, inertia))
    reference = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, inertia, "model-exchange"), rk4)
    cs = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, inertia, "co-simulation"), base)
    assert same_bits(reference, cs)  # the FMI 2.0 ME plant at its substep is the CS plant (as there)
    assert np.max(np.abs(reference["plant.q"])) > 0.5  # the loop moved: not a comparison of zeros
    for controller in (controller_native_fmu, controller_fmi3_fmu):
        ours = simulate(loop(controller, plant_fmi3_fmu, scenario, inertia, "model-exchange"), rk4)
        assert same_bits(ours, reference), controller.path.name


@pytest.mark.parametrize("solver", [{"solver": "dopri5", "rtol": 1e-8}, {"solver": "cvode", "rtol": 1e-8},
                                    {"solver": "euler", "rk4_step": 1e-4}], ids=["dopri5", "cvode", "euler"])
def test_every_solver_gives_the_fmi2_me_plants_loop_bit_for_bit(controller_fmi3_fmu, plant_native_fmu,
                                                                 plant_fmi3_fmu, solver):
    scenario = scenario_named("t4_hardware_steps")  # SEA torque loop, 1 ms delay, 17-bit encoder with noise
    config = SimulationConfig(stop_time=0.5, step=scenario["simulation"]["step"], progress=False, **solver)
    fmi2, fmi3 = (simulate(loop(controller_fmi3_fmu, plant, scenario, 0.187, "model-exchange"), config)
                  for plant in (plant_native_fmu, plant_fmi3_fmu))
    assert same_bits(fmi2, fmi3) and np.ptp(fmi3["plant.q"]) > 0.5


def test_another_rk4_substep_is_not_bit_for_bit(controller_fmi3_fmu, plant_native_fmu, plant_fmi3_fmu):
    """The case that must fail the bit-for-bit check: the FMI 3.0 plant at half the substep of the reference."""
    scenario = scenario_named("t4_hardware_steps")
    base = SimulationConfig(stop_time=0.2, step=0.001, progress=False, solver="rk4")
    substep = max_substep(scenario, 0.187)
    reference = simulate(loop(controller_fmi3_fmu, plant_native_fmu, scenario, 0.187, "model-exchange"),
                         replace(base, rk4_step=substep))
    half = simulate(loop(controller_fmi3_fmu, plant_fmi3_fmu, scenario, 0.187, "model-exchange"),
                    replace(base, rk4_step=0.5 * substep))
    assert not same_bits(reference, half) and np.max(np.abs(reference["plant.q"] - half["plant.q"])) < 1e-9


PLANT_CASES = {"ideal": {"sea_wn": 0.0, "sea_delay": 0.0, "J": 0.5, "mgl": 2.0},
               "sea_delayed_encoder": {"J": 0.187, "enc_res": 1e-4, "sample_period": 0.001}}
INPUTS = np.array([(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 1.0, 0.0), (0.6, 1.0, 0.0), (0.6, -2.0, 0.0),
                   (1.0, -2.0, 0.0)], dtype=[("time", float), ("tau_cmd", float), ("tau_dist", float)])


def fmpy_me(fmu, start: dict, rtol: float) -> np.ndarray:
    return simulate_fmu(str(fmu.path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                        stop_time=1.0, output_interval=0.001, input=INPUTS, start_values=start,
                        output=["q", "tau_act", "q_meas"], record_events=False)


@pytest.mark.parametrize("case", PLANT_CASES)
@pytest.mark.parametrize("solver", ["cvode", "dopri5"])
def test_the_plant_alone_follows_fmpys_model_exchange_simulation(plant_fmi3_fmu, case, solver):
    """tau_cmd steps to 1 N.m at 0.1 s and to -2 N.m at 0.6 s (on the 1 ms grid: the master holds it over each
    step, fmpy switches it there too). cvode at rtol 1e-10 is fmpy's CVode at rtol 1e-10 to 1e-8 rad (measured
    1.0e-9 with the SEA loop, whose error against fmpy at rtol 1e-12 is 1.8e-7 rad in both: CVode's atol = rtol *
    nominal 1e3 of the torque rate); dopri5 at rtol 1e-10 is within 5e-9 rad of fmpy at rtol 1e-12 (fmpy's own
    error there 1.9e-9 rad against a 1e-5 s RK4; dopri5's 8e-13). q_meas too, but where the roundings put q on the
    other side of an encoder level (one level, enc_res, on under 1 % of the rows)."""
    start = PLANT_CASES[case]
    system = System(components=(Component("plant", plant_fmi3_fmu.path, start, interface="model-exchange"),),
                    signals={"plant.tau_cmd": Table((0.0, 0.1, 0.6), (0.0, 1.0, -2.0))},
                    record=("plant.q", "plant.tau_act", "plant.q_meas"))
    ours = simulate(system, SimulationConfig(stop_time=1.0, step=0.001, progress=False, solver=solver, rtol=1e-10))
    theirs = fmpy_me(plant_fmi3_fmu, start, 1e-10 if solver == "cvode" else 1e-12)
    assert len(ours) == len(theirs) == 1001
    np.testing.assert_allclose(ours["time"], theirs["time"], rtol=0, atol=1e-12)
    bound = 1e-8 if solver == "cvode" else 5e-9
    assert np.max(np.abs(ours["plant.q"] - theirs["q"])) < bound and np.ptp(ours["plant.q"]) > 0.1
    reading = np.abs(ours["plant.q_meas"] - theirs["q_meas"])
    assert np.mean(reading < bound) > 0.99 and reading.max() <= start.get("enc_res", 0.0) + bound
    assert np.max(np.abs(ours["plant.q"] - theirs["q"][::-1])) > 1e-3  # must fail: the comparison sees the motion


# ---- which interface, failures ----

def test_the_interface_is_chosen_as_for_fmi2(plant_fmi3_fmu, controller_fmi3_fmu):
    """Both interfaces: co-simulation unless model exchange is asked for; a missing interface is refused."""
    for interface, kind in ((None, FmuSlave3), ("co-simulation", FmuSlave3), ("model-exchange", FmuModel3)):
        instance = fmi.instantiate("plant", plant_fmi3_fmu.path, reuse=False, interface=interface)
        try:
            assert type(instance) is kind, interface
        finally:
            instance.free()
    with pytest.raises(ConfigurationError, match="component 'ctrl': interface = 'model-exchange' but "
                                                 "PHDController_fmi3.fmu has no model-exchange interface"):
        fmi.instantiate("ctrl", controller_fmi3_fmu.path, interface="model-exchange")


def test_an_error_names_the_fmu_the_fmi3_function_and_the_time(plant_fmi3_fmu):
    system = System(components=(Component("plant", plant_fmi3_fmu.path, {"J": -1.0}, interface="model-exchange"),))
    with pytest.raises(SimulationError) as raised:
        simulate(system, SimulationConfig(stop_time=0.1, step=0.001, progress=False))
    assert str(raised.value).startswith("plant: fmi3ExitInitializationMode returned Error at t = 0.0 s: ")
    assert "parameter J = -1.0 is not allowed; the inertia must be > 0" in str(raised.value)


def test_a_discarded_input_ends_the_run_with_its_rows_as_for_fmi2(plant_native_fmu, plant_fmi3_fmu):
    """A NaN input from 0.05 s: the plant discards fmi3GetContinuousStateDerivatives there; the run ends with the
    rows before it and one line naming the FMU, the function and the time, as the FMI 2.0 ME plant's does."""
    failures = []
    for fmu in (plant_native_fmu, plant_fmi3_fmu):
        system = System(components=(Component("plant", fmu.path, {}, interface="model-exchange"),),
                        signals={"plant.tau_dist": Step(0.05, float("nan"))}, record=("plant.q",))
        with pytest.raises(PartialResultError) as raised:
            simulate(system, SimulationConfig(stop_time=0.1, step=0.001, progress=False, solver="rk4"))
        failures.append(raised.value)
    fmi2, fmi3 = failures
    assert str(fmi3).startswith("plant: fmi3GetContinuousStateDerivatives returned Discard at t = 0.05 s: ")
    assert str(fmi3).split(" returned ", 1)[1] == str(fmi2).split(" returned ", 1)[1]
    assert fmi3.result.tobytes() == fmi2.result.tobytes() and fmi3.result["time"][-1] == 0.05
