"""Cost per macro step of the closed loop controller + plant (ideal actuator, 1 ms step), side by side in one run:

    (a) Python loop + pythonfmu FMUs      (b) compiled loop + pythonfmu FMUs
    (c) Python loop + native FMUs         (d) compiled loop + native FMUs
    (e) ecos and (f) libcosim on each FMU kind
    (g) the floor: a numba loop making the master's FMI calls, with nothing recorded

Each line runs once per round, the rounds interleave the lines, and the table gives the median and the range
(min-max) over the rounds, in microseconds per macro step. Only the stepping is timed (not instantiation or
initialization). --load also measures every line with one core kept busy by a process the benchmark starts (and
stops by its PID), and prints both tables.

    python benchmarks/bench_master_overhead.py [--rounds 5] [--load]

The FMI calls per macro step (Gauss-Seidel, every step recorded), counted in both loops: fmi2SetReal(ctrl: q,
qd), fmi2DoStep(ctrl), fmi2GetReal(ctrl: tau), fmi2SetReal(plant: tau_cmd), fmi2DoStep(plant), fmi2GetReal(plant:
q_meas, qd_meas, q, qd, tau_act). None is redundant: the controller's inputs change every step, its tau is read
once (for the plant and the record), and the plant's one read serves both the record and the controller's next
inputs (the controller has no direct feedthrough, so no inputs are set again after the step). The floor (g)
makes exactly these six calls with the same value references, so (d) / (g) and (b) / (g) measure the master's
own work: the bookkeeping between the calls, recording, and the chunks' set-up.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from cosim.master.observers import Observer
from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.fmus.build import build_controller
from cosim.fmus.native_build import build_controller_native
from cosim.fmus.plant_build import build_plant, build_plant_native

H = 1e-3
CTRL = {"q_des": 1.0, "law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05}
PLANT = {"J": 0.187, "sea_wn": 0.0, "sea_delay": 0.0}
STEPS = {"pythonfmu": 10_000, "native": 100_000}  # per run: enough for >= 0.1 s of stepping on either kind


def run_master(ctrl_fmu, plant_fmu, steps, loop):
    """Seconds per step from the first tenth of the run to its end, and q. The timing observer runs every tenth
    of the run only: each observer call ends a chunk of the compiled loop, which costs a few us."""
    system = standard_closed_loop(ctrl_fmu, plant_fmu, CTRL, PLANT)
    marks = []
    result = simulate(system, SimulationConfig(stop_time=steps * H, step=H, progress=False, loop=loop),
                      observers=[Observer(steps // 10, lambda n, t: marks.append((n, time.perf_counter())))])
    (n0, t0), (n1, t1) = marks[0], marks[-1]
    return (t1 - t0) / (n1 - n0), result["plant.q"]


def _floor_kernel():
    from numba import njit

    from cosim.master.compiled_kernel import _call_do_step, _call_real_access

    @njit(nogil=True)
    def loop(steps, h, c, p, fc, fp, c_in, c_out, p_in, p_out, c_vals, p_vals):
        for n in range(steps):  # Gauss-Seidel: controller on the plant's readings, then the plant
            t = n * h
            _call_real_access(fc[1], c, c_in.ctypes.data, 2, p_vals.ctypes.data)  # ctrl.q, qd = plant.q_meas, qd_meas
            _call_do_step(fc[2], c, t, h, 1)
            _call_real_access(fc[0], c, c_out.ctypes.data, 1, c_vals.ctypes.data)  # ctrl.tau
            _call_real_access(fp[1], p, p_in.ctypes.data, 1, c_vals.ctypes.data)  # plant.tau_cmd = ctrl.tau
            _call_do_step(fp[2], p, t, h, 1)
            _call_real_access(fp[0], p, p_out.ctypes.data, p_out.shape[0], p_vals.ctypes.data)
        return p_vals[0]

    return loop


def run_floor(ctrl_fmu, plant_fmu, steps):
    """The FMI calls the master makes per macro step, from numba, nothing recorded: fmi2SetReal(ctrl.q, qd),
    fmi2DoStep(ctrl), fmi2GetReal(ctrl.tau), fmi2SetReal(plant.tau_cmd), fmi2DoStep(plant), fmi2GetReal of the
    plant's five published values (q_meas, qd_meas for the controller, q, qd, tau_act for the record), with the
    master's own value-reference lists (cosim.master.coupling.Coupling of the same system)."""
    from cosim.master.coupling import Coupling
    from cosim.master.fmi import instantiate

    system = standard_closed_loop(ctrl_fmu, plant_fmu, CTRL, PLANT)
    ctrl, plant = instantiate("ctrl", ctrl_fmu), instantiate("plant", plant_fmu)
    try:
        coupling = Coupling(system, [ctrl, plant], list(system.record))
        assert coupling.step_order == [0, 1] and not coupling.settle  # the order the loop below hard-codes
        for slave, values in ((ctrl, CTRL), (plant, PLANT)):
            slave.enter_initialization(0.0)
            slave.set_start_values(values)
        plant.exit_initialization()
        ctrl.exit_initialization()

        native = [s.native_calls() for s in (ctrl, plant)]
        fns = [np.array([c.get_real, c.set_real, c.do_step], dtype=np.int64) for c in native]
        vrs = [np.array(access.value_references, dtype=np.uint32) for access in
               (coupling.inputs[0], coupling.outputs[0], coupling.inputs[1], coupling.outputs[1])]
        assert [len(v) for v in vrs] == [2, 1, 1, 5]
        args = (H, native[0].component, native[1].component, fns[0], fns[1], *vrs, np.zeros(1), np.zeros(5))
        kernel = _floor_kernel()
        kernel(1, *args)  # compile outside the timing
        start = time.perf_counter()
        kernel(steps, *args)
        return (time.perf_counter() - start) / steps, None
    finally:
        ctrl.free()
        plant.free()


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
    sim.terminate()
    sim.free()
    structure.free()
    return seconds / steps, None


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


LINES = {  # key: (label, runner)
    "a": ("(a) Python loop", lambda c, p, n: run_master(c, p, n, "python")),
    "b": ("(b) compiled loop", lambda c, p, n: run_master(c, p, n, "compiled")),
    "e": ("(e) ecos", run_ecos),
    "f": ("(f) libcosim", run_libcosim),
    "g": ("(g) floor: numba FMI calls", run_floor),
}
ROWS = [("a", "pythonfmu"), ("b", "pythonfmu"), ("a", "native"), ("b", "native"), ("e", "pythonfmu"),
        ("e", "native"), ("f", "pythonfmu"), ("f", "native"), ("g", "pythonfmu"), ("g", "native")]


def measure(fmus: dict, rounds: int) -> dict:
    """{(line, kind): [us per step per round]}; the lines interleave within each round."""
    costs: dict = {}
    trajectories: dict = {}
    for _ in range(rounds):
        for line, kind in ROWS:
            per_step, q = LINES[line][1](*fmus[kind], STEPS[kind])
            costs.setdefault((line, kind), []).append(per_step * 1e6)
            if q is not None:
                trajectories[(line, kind)] = q
    q = list(trajectories.values())
    assert all(np.array_equal(q[0][:len(x)], x[:len(q[0])]) for x in q), "the loops disagree"
    return costs


def table(costs: dict, state: str) -> str:
    def cell(line, kind):
        values = costs[(line, kind)]
        return f"{statistics.median(values):9.2f} ({min(values):.2f}-{max(values):.2f})"

    lines = [f"### {state}: us per macro step, median (range) over {len(costs[('a', 'native')])} rounds", "",
             "| line | pythonfmu FMUs | native FMUs |", "|---|---|---|"]
    labels = {"a": "(a)/(c) Python loop", "b": "(b)/(d) compiled loop", "e": "(e) ecos", "f": "(f) libcosim",
              "g": "(g) floor: numba, same FMI calls, nothing recorded"}
    for line in "abefg":
        lines.append(f"| {labels[line]} | {cell(line, 'pythonfmu')} | {cell(line, 'native')} |")

    def med(line, kind):
        return statistics.median(costs[(line, kind)])

    lines += ["", "ratios of medians (goals in brackets):",
              f"- (d) / (g) native = {med('b', 'native') / med('g', 'native'):.2f}   [<= 1.5]",
              f"- (b) / (g) pythonfmu = {med('b', 'pythonfmu') / med('g', 'pythonfmu'):.2f}   [<= 1.1]",
              f"- ecos / (d) on native = {med('e', 'native') / med('b', 'native'):.1f}   [>= 3]",
              f"- libcosim / (d) on native = {med('f', 'native') / med('b', 'native'):.1f}   [>= 3]",
              f"- ecos / (b) on pythonfmu = {med('e', 'pythonfmu') / med('b', 'pythonfmu'):.2f}   [>= 1]",
              f"- (a) / (d) = {med('a', 'pythonfmu') / med('b', 'native'):.0f}   [>= 100]"]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds per table (5)")
    parser.add_argument("--load", action="store_true",
                        help="also measure with one core kept busy by a load process, and print both tables")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as build:
        fmus = {"pythonfmu": (build_controller(build), build_plant(build)),
                "native": (build_controller_native(build), build_plant_native(build))}
        print(table(measure(fmus, args.rounds), "no added load"), flush=True)
        if args.load:
            load = subprocess.Popen([sys.executable, "-c", "while True: pass"])
            try:
                print("\n" + table(measure(fmus, args.rounds), "one core kept busy by a load process"), flush=True)
            finally:
                load.kill()
                load.wait()


if __name__ == "__main__":
    main()
