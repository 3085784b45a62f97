"""The master's Jacobi results equal ecos's and OSP libcosim's for the same closed loop (values read through
their APIs, not ecos's 6-decimal CSV): the hardware-like T.4 loop with SEA lag, delay, filter and a quantizing
encoder, under gravity; with the pythonfmu FMUs and with their native twins.

ecos and libcosim set connected inputs once, after every instance has left initialization mode, while the master
initializes each instance after the sources its initial outputs depend on. The two agree when the plant's initial
readings equal the controller's start inputs: here a noise-free encoder starting on a quantization level (with
encoder noise, the master's first torque sees the first noisy reading and theirs does not)."""
import numpy as np
import pytest

from cosim.master.execution import SimulationConfig, simulate
from cosim.master.system import Component, Connection, System
from tests.support.other_hosts import ecos_run, libcosim_run

pytestmark = pytest.mark.hosts
H, STEPS = 1e-3, 1500
CTRL = {"q_des": 1.0, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PLANT = {"J": 0.187, "mgl": 0.5, "enc_res": 1e-4}
LINKS = [("plant.q_meas", "ctrl.q"), ("plant.qd_meas", "ctrl.qd"), ("ctrl.tau", "plant.tau_cmd")]


@pytest.fixture
def master(twin_fmus):
    controller_fmu, plant_fmu = twin_fmus
    components = (Component("ctrl", controller_fmu.path, CTRL), Component("plant", plant_fmu.path, PLANT))
    system = System(components=components,
                    connections=tuple(Connection(a, b) for a, b in LINKS), record=("plant.q",))
    q = simulate(system, SimulationConfig(stop_time=STEPS * H, step=H, algorithm="jacobi"))["plant.q"]
    assert q.max() > 1.2  # overshoots: a non-trivial comparison
    return q


def run_other(run, controller_fmu, plant_fmu):
    return run("plant.q", STEPS, H, fmus={"ctrl": controller_fmu, "plant": plant_fmu}, connections=LINKS,
               values={"ctrl": CTRL, "plant": PLANT})


@pytest.mark.parametrize("twin", ["python", "native"])
def test_ecos_equals_the_master(twin_fmus, master):
    assert np.max(np.abs(run_other(ecos_run, *twin_fmus) - master)) < 1e-9


@pytest.mark.parametrize("twin", ["python", "native"])
def test_libcosim_equals_the_master(twin_fmus, master):
    """libcosim's record starts at t = h."""
    assert np.max(np.abs(run_other(libcosim_run, *twin_fmus) - master[1:])) < 1e-9
