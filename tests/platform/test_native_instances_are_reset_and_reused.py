"""C instances are reset (fmi2Reset) and reused where the reset is trusted: this project's native twins (marked by
their generationTool) and FMUs the user names in PHD_COSIM_TRUST_RESET. A reused twin gives the rows of a fresh one
bit for bit, also after runs with other values and a failing run in between; an instance that failed is never
reused. The checks are not vacuous: skipping the reset, or opting in a C FMU whose fmi2Reset is a no-op
(tests/support/fmus/stair_fmu), gives different rows."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.fmi.fmi2_cs import FmuSlave
from cosim.master.system import Component, System
from cosim.platform import instance_pool

T4_PHD = {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0, "q_des": 1.0}
NOISY_PLANT = {"J": 0.187, "enc_res": 4.79e-5, "noise_std": 2e-5, "seed": 1}  # hidden state: the noise generator
OTHER_CTRL = {"law": 2, "k": 30.0, "b": 1.83, "q_des": -0.5, "wc": 40.0}
OTHER_PLANT = {"J": 1.0, "enc_res": 1e-3, "noise_std": 1e-3, "seed": 7, "q0": 0.3}
CONFIG = SimulationConfig(stop_time=0.3, step=1e-3, progress=False)
FRESH = SimulationConfig(stop_time=0.3, step=1e-3, progress=False, reuse_instances=False)


@pytest.fixture(autouse=True)
def empty_pool(monkeypatch):
    monkeypatch.delenv(instance_pool.TRUST_ENV, raising=False)
    instance_pool.free_pooled_instances()
    yield
    instance_pool.free_pooled_instances()


def loop(controller, plant, ctrl, plant_values):
    return standard_closed_loop(controller.path, plant.path, ctrl, plant_values)


def test_reused_native_twins_equal_fresh_ones_after_other_values_and_a_failing_run(controller_native_fmu,
                                                                                     plant_native_fmu):
    t4 = loop(controller_native_fmu, plant_native_fmu, T4_PHD, NOISY_PLANT)
    fresh = simulate(t4, FRESH)
    assert instance_pool.pooled_count() == 0
    simulate(loop(controller_native_fmu, plant_native_fmu, OTHER_CTRL, OTHER_PLANT), CONFIG)
    assert sorted(instance_pool.pooled_names()) == ["ctrl", "plant"]  # the C twins are pooled now
    with pytest.raises(PartialResultError):  # J < 0: the plant returns fmi2Error leaving initialization
        simulate(loop(controller_native_fmu, plant_native_fmu, T4_PHD, {**NOISY_PLANT, "J": -1.0}), CONFIG)
    assert instance_pool.pooled_names() == ["ctrl"]  # the failed plant is not reused; the healthy controller is
    after_failure = simulate(t4, CONFIG)
    assert after_failure.dtype == fresh.dtype and after_failure.tobytes() == fresh.tobytes()
    simulate(loop(controller_native_fmu, plant_native_fmu, OTHER_CTRL, OTHER_PLANT), CONFIG)
    both_reused = simulate(t4, CONFIG)
    assert both_reused.tobytes() == fresh.tobytes()


def test_skipping_the_reset_of_a_native_twin_shows(controller_native_fmu, plant_native_fmu, monkeypatch):
    t4 = loop(controller_native_fmu, plant_native_fmu, T4_PHD, NOISY_PLANT)
    fresh = simulate(t4, FRESH)
    monkeypatch.setattr(FmuSlave, "_reset", lambda self: True)  # what reuse without fmi2Reset would give
    simulate(loop(controller_native_fmu, plant_native_fmu, OTHER_CTRL, OTHER_PLANT), CONFIG)
    stale = simulate(t4, CONFIG)
    assert stale.tobytes() != fresh.tobytes()


def stair(fmu) -> System:
    return System(components=(Component("stair", fmu.path, {"u": 1.0}),), record=("stair.counter",))


def test_a_c_fmu_is_pooled_only_when_its_reset_is_trusted(stair_fmu, monkeypatch):
    """StairFmu's fmi2Reset does nothing (its step counter keeps counting): not trusted, it is freed after each run
    and every run counts 1..300; opted in by PHD_COSIM_TRUST_RESET, the reused instance counts on from 300."""
    first = simulate(stair(stair_fmu), CONFIG)
    np.testing.assert_array_equal(first["stair.counter"], np.arange(301))
    assert instance_pool.pooled_count() == 0
    assert simulate(stair(stair_fmu), CONFIG).tobytes() == first.tobytes()
    monkeypatch.setenv(instance_pool.TRUST_ENV, "SomethingElse, StairFmu")
    simulate(stair(stair_fmu), CONFIG)
    assert instance_pool.pooled_names() == ["stair"]
    reused = simulate(stair(stair_fmu), CONFIG)
    np.testing.assert_array_equal(reused["stair.counter"], 300 + np.arange(301))  # the no-op reset shows


def test_a_bad_trust_list_is_a_one_line_error(stair_fmu, monkeypatch):
    monkeypatch.setenv(instance_pool.TRUST_ENV, "StairFmu;rm")
    with pytest.raises(ValueError, match=r"^environment variable PHD_COSIM_TRUST_RESET = 'StairFmu;rm' is not "
                                         r"allowed: 'StairFmu;rm' is not a model identifier"):
        simulate(stair(stair_fmu), CONFIG)
