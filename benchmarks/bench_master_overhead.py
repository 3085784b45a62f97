"""Cost per macro step of the master against a hand-written raw-ctypes loop, ecos and libcosim, measured side by
side in one run on the same two FMUs: the closed loop controller + plant (ideal actuator), 1 ms step.

    python benchmarks/bench_master_overhead.py [--seconds 60]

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

from cosim.execution import SimulationConfig, simulate
from cosim.scenarios.standard_loop import RECORD, standard_closed_loop
from fmu_src.build import build_controller
from plants.build import build_plant

H = 1e-3
CTRL = {"q_des": 1.0, "law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05}
PLANT = {"J": 0.187, "sea_wn": 0.0, "sea_delay": 0.0}


def run_master(ctrl_fmu, plant_fmu, steps):
    system = standard_closed_loop(ctrl_fmu, plant_fmu, CTRL, PLANT)
    start = time.perf_counter()
    result = simulate(system, SimulationConfig(stop_time=steps * H, step=H, progress=False))
    return time.perf_counter() - start, result["plant.q"]


def run_raw(ctrl_fmu, plant_fmu, steps):
    """The same FMI calls as the master's Gauss-Seidel step and recorder, straight through ctypes."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    slaves, vr = [], {}
    start = time.perf_counter()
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
    plant.exitInitializationMode()
    lib_c, lib_p = ctrl.dll, plant.dll
    c, p = ctrl.component, plant.component
    Arr, Vr = ctypes.c_double * 4, ctypes.c_uint * 4
    feedback_vr = Vr(vr["plant"]["q_meas"], vr["plant"]["qd_meas"])
    feedback_in = Vr(vr["ctrl"]["q"], vr["ctrl"]["qd"])
    tau_vr, cmd_vr = Vr(vr["ctrl"]["tau"]), Vr(vr["plant"]["tau_cmd"])
    rec_p = Vr(*[vr["plant"][n.split(".")[1]] for n in RECORD if n.startswith("plant.")])
    rec_c = Vr(*[vr["ctrl"][n.split(".")[1]] for n in RECORD if n.startswith("ctrl.")])
    n_p, n_c = sum(n.startswith("plant.") for n in RECORD), sum(n.startswith("ctrl.") for n in RECORD)
    buf, tau, out_p, out_c = Arr(), Arr(), Arr(), Arr()
    table = np.empty((steps + 1, 1 + n_p + n_c))
    lib_p.fmi2GetReal(p, feedback_vr, 2, buf)
    lib_c.fmi2SetReal(c, feedback_in, 2, buf)
    ctrl.exitInitializationMode()

    def record(row, t):
        lib_p.fmi2GetReal(p, rec_p, n_p, out_p)
        lib_c.fmi2GetReal(c, rec_c, n_c, out_c)
        table[row, 0] = t
        table[row, 1:1 + n_p] = out_p[:n_p]
        table[row, 1 + n_p:] = out_c[:n_c]

    record(0, 0.0)
    for n in range(steps):
        t = n * H
        lib_p.fmi2GetReal(p, feedback_vr, 2, buf)
        lib_c.fmi2SetReal(c, feedback_in, 2, buf)
        if lib_c.fmi2DoStep(c, ctypes.c_double(t), ctypes.c_double(H), 1):
            raise RuntimeError("controller step failed")
        lib_c.fmi2GetReal(c, tau_vr, 1, tau)
        lib_p.fmi2SetReal(p, cmd_vr, 1, tau)
        if lib_p.fmi2DoStep(p, ctypes.c_double(t), ctypes.c_double(H), 1):
            raise RuntimeError("plant step failed")
        record(n + 1, t + H)
    for s in slaves:
        s.terminate()
        s.freeInstance()
    return time.perf_counter() - start, table[:, 1]


def run_ecos(ctrl_fmu, plant_fmu, steps):
    from ecospy import EcosSimulation, EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("ctrl", str(ctrl_fmu))
    structure.add_model("plant", str(plant_fmu))
    for a, b in (("plant::q_meas", "ctrl::q"), ("plant::qd_meas", "ctrl::qd"), ("ctrl::tau", "plant::tau_cmd")):
        structure.make_real_connection(a, b)
    structure.add_parameter_set("p", {f"ctrl::{k}": v for k, v in CTRL.items()} |
                                {f"plant::{k}": v for k, v in PLANT.items()})
    start = time.perf_counter()
    sim = EcosSimulation(structure=structure, step_size=H)
    sim.init(parameter_set="p")
    sim.step(steps)
    q = sim.get_real("plant::q")
    sim.terminate()
    sim.free()
    return time.perf_counter() - start, q


def run_libcosim(ctrl_fmu, plant_fmu, steps):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    vr = {n: {v.name: v.valueReference for v in read_model_description(str(f)).modelVariables}
          for n, f in (("ctrl", ctrl_fmu), ("plant", plant_fmu))}
    start = time.perf_counter()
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
    execution.step(steps)
    return time.perf_counter() - start, None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated time [s] (60)")
    steps = round(parser.parse_args().seconds / H)
    with tempfile.TemporaryDirectory() as build:
        ctrl_fmu, plant_fmu = build_controller(build), build_plant(build)
        costs = {}
        for name, run in (("raw ctypes loop", run_raw), ("phd-cosim master", run_master), ("ecos", run_ecos),
                          ("libcosim", run_libcosim)):
            seconds, _ = run(ctrl_fmu, plant_fmu, steps)
            costs[name] = seconds / steps * 1e6
            print(f"{name:18s} {costs[name]:8.1f} us/step  ({seconds:.2f} s for {steps} steps)")
    master = costs["phd-cosim master"]
    print(f"master / raw ctypes loop = {master / costs['raw ctypes loop']:.3f}   (goal <= 1.3)")
    print(f"ecos / master            = {costs['ecos'] / master:.2f}    (goal >= 8)")
    print(f"libcosim / master        = {costs['libcosim'] / master:.2f}    (goal >= 8)")


if __name__ == "__main__":
    main()
