"""The master's Jacobi results equal ecos's and OSP libcosim's for the same closed loop (values read through
their APIs, not ecos's 6-decimal CSV): the hardware-like T.4 loop with SEA lag, delay, filter and a quantizing
encoder, under gravity.

ecos and libcosim set connected inputs once, after every instance has left initialization mode, while the master
initializes each instance after the sources its initial outputs depend on. The two agree when the plant's initial
readings equal the controller's start inputs: here a noise-free encoder starting on a quantization level (with
encoder noise, the master's first torque sees the first noisy reading and theirs does not)."""
import numpy as np
import pytest

from cosim.execution import SimulationConfig, simulate
from cosim.system import Component, Connection, System

H, STEPS = 1e-3, 1500
CTRL = {"q_des": 1.0, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PLANT = {"J": 0.187, "mgl": 0.5, "enc_res": 1e-4}
LINKS = [("plant.q_meas", "ctrl.q"), ("plant.qd_meas", "ctrl.qd"), ("ctrl.tau", "plant.tau_cmd")]


@pytest.fixture(scope="module")
def master(controller_fmu, plant_fmu):
    components = (Component("ctrl", controller_fmu.path, CTRL), Component("plant", plant_fmu.path, PLANT))
    system = System(components=components,
                    connections=tuple(Connection(a, b) for a, b in LINKS), record=("plant.q",))
    q = simulate(system, SimulationConfig(stop_time=STEPS * H, step=H, algorithm="jacobi"))["plant.q"]
    assert q.max() > 1.2  # overshoots: a non-trivial comparison
    return q


def test_ecos_equals_the_master(controller_fmu, plant_fmu, master):
    from ecospy import EcosSimulation, EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("ctrl", str(controller_fmu.path))
    structure.add_model("plant", str(plant_fmu.path))
    for a, b in LINKS:
        structure.make_real_connection(a.replace(".", "::"), b.replace(".", "::"))
    values = {f"ctrl::{k}": v for k, v in CTRL.items()} | {f"plant::{k}": v for k, v in PLANT.items()}
    structure.add_parameter_set("params", values)
    sim = EcosSimulation(structure=structure, step_size=H)
    try:
        sim.init(parameter_set="params")
        q = [sim.get_real("plant::q")]
        for _ in range(STEPS):
            sim.step(1)
            q.append(sim.get_real("plant::q"))
        sim.terminate()
    finally:
        sim.free()
        structure.free()
    assert np.max(np.abs(np.array(q) - master)) < 1e-9


def test_libcosim_equals_the_master(controller_fmu, plant_fmu, master):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(round(H * 1e9))
    fmus = {"ctrl": controller_fmu, "plant": plant_fmu}
    index = {name: execution.add_local_slave(CosimLocalSlave(str(f.path), name)) for name, f in fmus.items()}
    for a, b in LINKS:
        (sa, va), (sb, vb) = a.split("."), b.split(".")
        execution.connect_real_variables(index[sa], fmus[sa].vr[va], index[sb], fmus[sb].vr[vb])
    for name, values in (("ctrl", CTRL), ("plant", PLANT)):
        for k, v in values.items():
            if isinstance(v, int):
                execution.integer_initial_value(index[name], fmus[name].vr[k], v)
            else:
                execution.real_initial_value(index[name], fmus[name].vr[k], v)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    q = []
    for _ in range(STEPS):
        execution.step(1)
        q.append(observer.last_real_values(index["plant"], [plant_fmu.vr["q"]])[0])
    assert np.max(np.abs(np.array(q) - master[1:])) < 1e-9
