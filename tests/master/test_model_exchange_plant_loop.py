"""The ME ArmPlant (ArmPlant_native.fmu's ModelExchange interface, integrated by the master) in the closed loop
with the CS controller equals the CS plant (its CoSimulation interface, which integrates itself), for T.1 at its
three inertias and T.4 hardware-like (SEA torque loop, 1 ms delay, 17-bit encoder with noise), first second:

- bit for bit with the same fixed-step RK4 and substep (contract 1: the master's rk4_step = the plant's max
  substep); another substep is the case that must fail;
- with CVode the difference is CVode's error, which grows with the number of macro steps because every step's new
  input restarts it (measured at rtol 1e-8: T.1 4.8e-5 / 5.7e-5 / 2.6e-5 rad over 5000 steps of 0.2 ms, T.4
  3.3e-8 / 2.3e-6 rad (the 17-bit encoder turns a rounding into a quantization level at the heavy inertia); at
  rtol 1e-12 at most 1.6e-8 rad): within 1e-6 rad at rtol 1e-12 everywhere, and at rtol 1e-8 within
  2 * steps * rtol (the error model; 1e-6 rad holds at rtol 1e-8 only for T.4's nominal arm);
- with dopri5 (a one-step method: nothing to restart) at rtol 1e-8 within 1e-6 rad everywhere (measured: T.1
  8.9e-15 / 6.0e-15 / 3.1e-15 rad, T.4 3.2e-10 / 5.6e-11 rad)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cosim.experiments.loader import bundled_scenarios, load_scenario
from cosim.experiments.step import controllers
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master.execution import SimulationConfig, simulate
from plants.ArmPlant.arm_dynamics import PlantParams

pytestmark = pytest.mark.timeout(600)
RECORD = ("plant.q", "plant.qd", "plant.q_meas", "plant.qd_meas", "plant.tau_act", "ctrl.tau")


def loop(ctrl_fmu, plant_fmu, scenario: dict, inertia: float, interface: str | None):
    params = controllers(scenario["cases"][0], scenario["nominal_inertia"])["PHD"]
    system = standard_closed_loop(ctrl_fmu.path, plant_fmu.path,
                                  {**scenario.get("controller", {}), **params, "q_des": scenario["target"]},
                                  {**scenario.get("plant", {}), "J": inertia}, RECORD)
    plant = replace(system.components[1], interface=interface)
    return replace(system, components=(system.components[0], plant))


def max_substep(scenario: dict, inertia: float) -> float | None:
    plant = {k: v for k, v in scenario.get("plant", {}).items()}
    substep = PlantParams(**{**plant, "J": inertia}).max_substep
    return substep if substep != float("inf") else None


SCENARIOS = [("t1_t3_steps", 15.0), ("t1_t3_steps", 50.0), ("t1_t3_steps", 300.0), ("t4_hardware_steps", 0.187),
             ("t4_hardware_steps", 1.00232)]


def scenario_named(name: str) -> dict:
    return load_scenario(next(p for p in bundled_scenarios() if p.stem == name))


@pytest.mark.parametrize("name, inertia", SCENARIOS)
def test_the_me_plant_equals_the_cs_plant(controller_native_fmu, plant_native_fmu, name, inertia):
    scenario = scenario_named(name)
    sim = scenario["simulation"]
    stop = 1.0  # the step response's rise and overshoot (the scenarios run 5 s)
    base = SimulationConfig(stop_time=stop, step=sim["step"], progress=False)
    cs = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, inertia, "co-simulation"), base)
    me_rk4 = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, inertia, "model-exchange"),
                      replace(base, solver="rk4", rk4_step=max_substep(scenario, inertia)))
    for name_ in RECORD:
        assert np.array_equal(cs[name_], me_rk4[name_]), name_  # bit for bit
    assert np.max(np.abs(cs["plant.q"])) > 0.5  # the loop moved: the comparison is not of two zeros
    steps = round(stop / sim["step"])
    for rtol, bound in ((1e-8, 2 * steps * 1e-8), (1e-12, 1e-6)):
        me_cvode = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, inertia, "model-exchange"),
                            replace(base, solver="cvode", rtol=rtol))
        assert np.max(np.abs(cs["plant.q"] - me_cvode["plant.q"])) <= bound, rtol
    me_dopri5 = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, inertia, "model-exchange"),
                         replace(base, solver="dopri5", rtol=1e-8))
    assert np.max(np.abs(cs["plant.q"] - me_dopri5["plant.q"])) <= 1e-6  # measured at most 3.3e-10 rad


def test_another_rk4_substep_is_not_bit_for_bit(controller_native_fmu, plant_native_fmu):
    """The case that must fail the bit-for-bit check: half the plant's substep (T.4: 8 substeps per 1 ms, not 4)."""
    scenario = scenario_named("t4_hardware_steps")
    base = SimulationConfig(stop_time=0.2, step=0.001, progress=False)
    cs = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, 0.187, "co-simulation"), base)
    half = simulate(loop(controller_native_fmu, plant_native_fmu, scenario, 0.187, "model-exchange"),
                    replace(base, solver="rk4", rk4_step=0.5 * max_substep(scenario, 0.187)))
    assert not np.array_equal(cs["plant.q"], half["plant.q"])
    assert np.max(np.abs(cs["plant.q"] - half["plant.q"])) < 1e-9  # the same solution all the same
