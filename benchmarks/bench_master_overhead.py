"""Cost per macro step of the master against a hand-written raw-ctypes loop, ecos and libcosim, measured side by
side in one run on the same two FMUs: the closed loop controller + plant (ideal actuator), 1 ms step. Only the
stepping is timed (instantiation and initialization are not): the master from its 1000th step to its last.

    python benchmarks/bench_master_overhead.py [--seconds 20] [--rounds 3]

Prints microseconds per step and the ratios the issue sets goals for (master / raw <= 1.3; ecos / master and
libcosim / master >= 8).
"""
from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from pathlib import Path

import numpy as np

from cosim.execution import Observer, SimulationConfig, simulate
from cosim.scenarios.standard_loop import RECORD, standard_closed_loop  # plant.q, plant.qd, plant.tau_act, ctrl.tau
from fmu_src.build import build_controller
from plants.build import build_plant

H = 1e-3
CTRL = {"q_des": 1.0, "law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05}
PLANT = {"J": 0.187, "sea_wn": 0.0, "sea_delay": 0.0}


def run_master(ctrl_fmu, plant_fmu, steps):
    """Seconds per step between the 1000th and the last step, and q."""
    system = standard_closed_loop(ctrl_fmu, plant_fmu, CTRL, PLANT)
    marks = []
    result = simulate(system, SimulationConfig(stop_time=steps * H, step=H, progress=False),
                      observers=[Observer(1000, lambda n, t: marks.append((n, time.perf_counter())))])
    (n0, t0), (n1, t1) = marks[0], marks[-1]
    return (t1 - t0) / (n1 - n0), result["plant.q"]


def run_raw(ctrl_fmu, plant_fmu, steps):
    """The FMI calls the master makes per Gauss-Seidel step and record, straight through ctypes: set the
    controller's inputs, step it, get its torque, set the plant's command, step it, get the plant's feedback and
    recorded outputs in one call (they are reused as the next step's feedback)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    slaves, vr = [], {}
    for name, path, values in (("ctrl", ctrl_fmu, CTRL), ("plant", plant_fmu, PLANT)):
        md = read_model_description(str(path))
        s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate()
        vr[name] = {v.name: v.valueReference for v in md.modelVariables}
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        for k, v in values.items():
            (s.setInteger if k == "law" else s.setReal)([vr[name][k]], [v])
        slaves.append(s)
    ctrl, plant = slaves
    lib_c, lib_p = ctrl.dll, plant.dll
    c, p = ctrl.component, plant.component
    plant_names = ["q_meas", "qd_meas"] + [n.split(".")[1] for n in RECORD if n.startswith("plant.")]
    plant_vr = (ctypes.c_uint * len(plant_names))(*[vr["plant"][n] for n in plant_names])
    plant_out = (ctypes.c_double * len(plant_names))()
    feedback_in = (ctypes.c_uint * 2)(vr["ctrl"]["q"], vr["ctrl"]["qd"])
    tau_vr, cmd_vr, tau = (ctypes.c_uint * 1)(vr["ctrl"]["tau"]), (ctypes.c_uint * 1)(vr["plant"]["tau_cmd"]), \
        (ctypes.c_double * 1)()
    n_plant = len(plant_names)
    table = np.empty((steps + 1, 1 + len(RECORD)))
    plant.exitInitializationMode()
    lib_p.fmi2GetReal(p, plant_vr, n_plant, plant_out)
    lib_c.fmi2SetReal(c, feedback_in, 2, plant_out)
    ctrl.exitInitializationMode()
    lib_c.fmi2GetReal(c, tau_vr, 1, tau)
    table[0] = [0.0, *plant_out[2:], tau[0]]
    start = time.perf_counter()
    for n in range(steps):
        t = n * H
        lib_c.fmi2SetReal(c, feedback_in, 2, plant_out)
        if lib_c.fmi2DoStep(c, ctypes.c_double(t), ctypes.c_double(H), 1):
            raise RuntimeError("controller step failed")
        lib_c.fmi2GetReal(c, tau_vr, 1, tau)
        lib_p.fmi2SetReal(p, cmd_vr, 1, tau)
        if lib_p.fmi2DoStep(p, ctypes.c_double(t), ctypes.c_double(H), 1):
            raise RuntimeError("plant step failed")
        lib_p.fmi2GetReal(p, plant_vr, n_plant, plant_out)
        table[n + 1] = [t + H, *plant_out[2:], tau[0]]
    seconds = time.perf_counter() - start
    for s in slaves:
        s.terminate()
        s.freeInstance()
    return seconds / steps, table[:, 1]


def run_ecos(ctrl_fmu, plant_fmu, steps):
    from ecospy import EcosSimulation, EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("ctrl", str(ctrl_fmu))
    structure.add_model("plant", str(plant_fmu))
    for a, b in (("plant::q_meas", "ctrl::q"), ("plant::qd_meas", "ctrl::qd"), ("ctrl::tau", "plant::tau_cmd")):
        structure.make_real_connection(a, b)
    structure.add_parameter_set("p", {f"ctrl::{k}": v for k, v in CTRL.items()} |
                                {f"plant::{k}": v for k, v in PLANT.items()})
    sim = EcosSimulation(structure=structure, step_size=H)
    sim.init(parameter_set="p")
    start = time.perf_counter()
    sim.step(steps)
    seconds = time.perf_counter() - start
    q = sim.get_real("plant::q")
    sim.terminate()
    sim.free()
    return seconds / steps, q


def run_libcosim(ctrl_fmu, plant_fmu, steps):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    vr = {n: {v.name: v.valueReference for v in read_model_description(str(f)).modelVariables}
          for n, f in (("ctrl", ctrl_fmu), ("plant", plant_fmu))}
    execution = CosimExecution.from_step_size(round(H * 1e9))
    index = {n: execution.add_local_slave(CosimLocalSlave(str(f), n)) for n, f in (("ctrl", ctrl_fmu),
                                                                                ("plant", plant_fmu))}
    for (sa, va), (sb, vb) in ((("plant", "q_meas"), ("ctrl", "q")), (("plant", "qd_meas"), ("ctrl", "qd")),
                               (("ctrl", "tau"), ("plant", "tau_cmd"))):
        execution.connect_real_variables(index[sa], vr[sa][va], index[sb], vr[sb][vb])
    for name, values in (("ctrl", CTRL), ("plant", PLANT)):
        for k, v in values.items():
            (execution.integer_initial_value if k == "law" else execution.real_initial_value)(
                index[name], vr[name][k], v)
    execution.step(1)  # libcosim initializes on its first step
    start = time.perf_counter()
    execution.step(steps - 1)
    return (time.perf_counter() - start) / (steps - 1), None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated time per run [s] (20)")
    parser.add_argument("--rounds", type=int, default=3,
                        help="raw loop and master run alternately this often; the fastest run of each counts (3)")
    args = parser.parse_args()
    steps = round(args.seconds / H)
    with tempfile.TemporaryDirectory() as build:
        ctrl_fmu, plant_fmu = build_controller(build), build_plant(build)
        costs, q = {}, {}
        for _ in range(args.rounds):  # alternating, so that machine noise hits both alike
            for name, run in (("raw ctypes loop", run_raw), ("phd-cosim master", run_master)):
                per_step, q[name] = run(ctrl_fmu, plant_fmu, steps)
                costs[name] = min(costs.get(name, per_step), per_step)
        for name, run in (("ecos", run_ecos), ("libcosim", run_libcosim)):
            costs[name], q[name] = run(ctrl_fmu, plant_fmu, steps)
    for name, cost in costs.items():
        print(f"{name:18s} {cost * 1e6:8.1f} us/step")
    same = np.array_equal(q["raw ctypes loop"], q["phd-cosim master"])
    print(f"master and raw loop give {'identical' if same else 'DIFFERENT'} trajectories; final q: master "
          f"{q['phd-cosim master'][-1]:.12f}, ecos (Jacobi) {q['ecos']:.12f} rad")
    master = costs["phd-cosim master"]
    print(f"master / raw ctypes loop = {master / costs['raw ctypes loop']:.3f}   (goal <= 1.3)")
    print(f"ecos / master            = {costs['ecos'] / master:.2f}    (goal >= 8)")
    print(f"libcosim / master        = {costs['libcosim'] / master:.2f}    (goal >= 8)")


if __name__ == "__main__":
    main()
