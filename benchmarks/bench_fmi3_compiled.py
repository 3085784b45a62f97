"""The compiled loop on the FMI 3.0 twins against the floor of the same FMI 3.0 calls (closed loop controller +
plant, ideal actuator, 1 ms step), beside the same on the FMI 2.0 twins; rounds interleave the lines, the table
gives the median and range in microseconds per macro step (stepping only, timed between the first and the last
tenth of the run).

    python benchmarks/bench_fmi3_compiled.py [--rounds 5] [--steps 100000] [--load]

--load measures every line again with one core kept busy by a process the benchmark starts (and stops by PID),
and prints both tables.

The floor makes, from numba, exactly the calls the master makes per macro step with the master's own value
references (as benchmarks/bench_master_overhead.py's line (g)): set(ctrl: q, qd), do step(ctrl), get(ctrl: tau),
set(plant: tau_cmd), do step(plant), get(plant: its five published values), in FMI 3.0's signatures (the count
of values passed, the do step's flags written to the adapter's buffer). Goal (issue 20): compiled / floor <= 1.5.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))  # `python benchmarks/bench_fmi3_compiled.py` from anywhere

from bench_master_overhead import CTRL, H, PLANT, run_floor, run_master  # noqa: E402
from cosim.fmus.native_build import build_controller_native
from cosim.fmus.native_fmi3 import build_controller_fmi3, build_plant_fmi3
from cosim.fmus.plant_build import build_plant_native


def _floor3_kernel():
    from numba import njit

    from cosim.master.compiled_kernel import _call_access3, _call_do_step3, _load_byte

    @njit(nogil=True)
    def loop(steps, h, c, p, fc, fp, c_out_flags, p_out_flags, c_in, c_out, p_in, p_out, c_vals, p_vals):
        for n in range(steps):  # Gauss-Seidel: controller on the plant's readings, then the plant
            t = n * h
            _call_access3(fc[1], c, c_in.ctypes.data, 2, p_vals.ctypes.data)
            if _call_do_step3(fc[2], c, t, h, c_out_flags) > 1 or _load_byte(c_out_flags + 1):
                return -1.0
            _call_access3(fc[0], c, c_out.ctypes.data, 1, c_vals.ctypes.data)
            _call_access3(fp[1], p, p_in.ctypes.data, 1, c_vals.ctypes.data)
            if _call_do_step3(fp[2], p, t, h, p_out_flags) > 1 or _load_byte(p_out_flags + 1):
                return -1.0
            _call_access3(fp[0], p, p_out.ctypes.data, p_out.shape[0], p_vals.ctypes.data)
        return p_vals[0]

    return loop


def run_floor3(ctrl_fmu, plant_fmu, steps):
    """The FMI 3.0 calls the master makes per macro step, from numba, nothing recorded (the flags of each do step
    read as the kernel reads them)."""
    from cosim.master.coupling import Coupling
    from cosim.master.fmi import instantiate
    from cosim.fmus.standard_loop import standard_closed_loop

    system = standard_closed_loop(ctrl_fmu, plant_fmu, CTRL, PLANT)
    ctrl, plant = instantiate("ctrl", ctrl_fmu), instantiate("plant", plant_fmu)
    try:
        coupling = Coupling(system, [ctrl, plant], list(system.record))
        assert coupling.step_order == [0, 1] and not coupling.settle
        for slave, values in ((ctrl, CTRL), (plant, PLANT)):
            slave.enter_initialization(0.0)
            slave.set_start_values(values)
        plant.exit_initialization()
        ctrl.exit_initialization()
        native = [s.native_calls() for s in (ctrl, plant)]
        assert all(c.abi == 3 for c in native)
        fns = [np.array([c.get_real, c.set_real, c.do_step], dtype=np.int64) for c in native]
        vrs = [np.array(access.value_references, dtype=np.uint32) for access in
               (coupling.inputs[0], coupling.outputs[0], coupling.inputs[1], coupling.outputs[1])]
        args = (H, native[0].component, native[1].component, fns[0], fns[1], native[0].step_out,
                native[1].step_out, *vrs, np.zeros(1), np.zeros(5))
        kernel = _floor3_kernel()
        kernel(1, *args)
        start = time.perf_counter()
        assert kernel(steps, *args) != -1.0
        return (time.perf_counter() - start) / steps, None
    finally:
        ctrl.free()
        plant.free()


def measure(fmus: dict, rounds: int, steps: int) -> dict:
    """{(line, FMI version): [us per macro step of each round]}, the lines interleaved within each round."""
    lines = {("compiled", "FMI 2.0"): lambda c, p: run_master(c, p, steps, "compiled")[0],
             ("floor", "FMI 2.0"): lambda c, p: run_floor(c, p, steps)[0],
             ("compiled", "FMI 3.0"): lambda c, p: run_master(c, p, steps, "compiled")[0],
             ("floor", "FMI 3.0"): lambda c, p: run_floor3(c, p, steps)[0],
             ("python", "FMI 3.0"): lambda c, p: run_master(c, p, steps // 10, "python")[0]}
    costs: dict = {}
    for _ in range(rounds):
        for (line, version), run in lines.items():
            costs.setdefault((line, version), []).append(run(*fmus[version]) * 1e6)
    return costs


def report(costs: dict, rounds: int, steps: int, title: str) -> None:
    print(f"### us per macro step, median (range) over {rounds} rounds, {steps} steps a run: {title}\n")
    print("| line | FMI 2.0 twins | FMI 3.0 twins |\n|---|---|---|")
    for line in ("compiled", "floor", "python"):
        cells = []
        for version in ("FMI 2.0", "FMI 3.0"):
            values = costs.get((line, version))
            cells.append(f"{statistics.median(values):.3f} ({min(values):.3f}-{max(values):.3f})" if values else "")
        print(f"| {line} | {' | '.join(cells)} |")
    for version in ("FMI 2.0", "FMI 3.0"):
        ratio = statistics.median(costs[("compiled", version)]) / statistics.median(costs[("floor", version)])
        print(f"\n{version}: compiled / floor = {ratio:.2f} (goal <= 1.5)")
    print(flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--load", action="store_true",
                        help="also measure with one core kept busy by a load process, and print both tables")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-fmi3-") as folder:  # the built FMUs, removed at the end
        fmus = {"FMI 2.0": (build_controller_native(folder), build_plant_native(folder)),
                "FMI 3.0": (build_controller_fmi3(folder), build_plant_fmi3(folder))}
        report(measure(fmus, args.rounds, args.steps), args.rounds, args.steps, "no added load")
        if args.load:
            load = subprocess.Popen([sys.executable, "-c", "while True: pass"])
            try:
                report(measure(fmus, args.rounds, args.steps), args.rounds, args.steps,
                       "one core kept busy by a load process")
            finally:
                load.kill()
                load.wait()


if __name__ == "__main__":
    main()
