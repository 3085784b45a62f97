"""The closed loop with the plant as a model-exchange component (ArmPlant_native.fmu's ModelExchange interface,
integrated by the master with rk4, cvode or dopri5) side by side with the same loop on its co-simulation interface
(the plant integrates itself), on the native controller, in interleaved rounds (one run of each variant per round, so
a busy machine slows all alike). Prints each variant's median wall time [s] with its range, the time per macro
step [us] and the ME variants' largest |q - q_CS| [rad].

    python benchmarks/bench_model_exchange.py [--rounds 5] [--stop-time 2] [--scenario t4_hardware_steps] [--J 0.187]

The loops run as `phd-cosim simulate` runs them (cosim.master.execution.simulate, Python loop: a system with an ME
component falls back to it; the CS variant also with loop="auto", as users get it: the compiled loop where it
pays off).
"""
from __future__ import annotations

import argparse
import atexit
import shutil
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--stop-time", type=float, default=2.0)
    parser.add_argument("--scenario", default="t4_hardware_steps", help="a bundled step scenario (its first case)")
    parser.add_argument("--J", type=float, default=None, help="inertia [kg.m2] (default: the scenario's first)")
    args = parser.parse_args(argv)

    from cosim.experiments.loader import bundled_scenarios, load_scenario
    from cosim.experiments.step import controllers
    from cosim.fmus.native_build import build_controller_native
    from cosim.fmus.plant_build import build_plant_native
    from cosim.fmus.standard_loop import standard_closed_loop
    from cosim.master.execution import SimulationConfig, simulate
    from plants.ArmPlant.arm_dynamics import PlantParams

    scenario = load_scenario(next(p for p in bundled_scenarios() if p.stem == args.scenario))
    inertia = args.J if args.J is not None else float(scenario["inertias"][0])
    folder = Path(tempfile.mkdtemp(prefix="bench_me_"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)  # the built FMUs, removed at exit
    ctrl_fmu, plant_fmu = build_controller_native(folder), build_plant_native(folder)
    params = controllers(scenario["cases"][0], scenario["nominal_inertia"])["PHD"]
    plant_start = {**scenario.get("plant", {}), "J": inertia}
    system = standard_closed_loop(ctrl_fmu, plant_fmu, {**scenario.get("controller", {}), **params,
                                                        "q_des": scenario["target"]}, plant_start)
    step = scenario["simulation"]["step"]
    base = SimulationConfig(stop_time=args.stop_time, step=step, progress=False)
    substep = PlantParams(**plant_start).max_substep

    def with_interface(interface):
        return replace(system, components=(system.components[0], replace(system.components[1], interface=interface)))

    variants = {
        "CS plant, loop auto": (with_interface("co-simulation"), base),
        "CS plant, Python loop": (with_interface("co-simulation"), replace(base, loop="python")),
        "ME plant, rk4 (plant's substep)": (with_interface("model-exchange"),
                                            replace(base, solver="rk4", rk4_step=None if substep == float("inf")
                                                    else substep)),
        "ME plant, cvode rtol 1e-8": (with_interface("model-exchange"), replace(base, solver="cvode", rtol=1e-8)),
        "ME plant, cvode rtol 1e-5": (with_interface("model-exchange"), replace(base, solver="cvode", rtol=1e-5)),
        "ME plant, dopri5 rtol 1e-8": (with_interface("model-exchange"), replace(base, solver="dopri5", rtol=1e-8)),
    }
    for s, c in variants.values():  # warm-up: binaries loaded, numba's kernel loaded, outside the clock
        simulate(s, c)
    times = {name: [] for name in variants}
    results = {}
    for _ in range(args.rounds):
        for name, (s, c) in variants.items():
            start = time.perf_counter()
            results[name] = simulate(s, c)
            times[name].append(time.perf_counter() - start)
    steps = round(args.stop_time / step)
    reference = results["CS plant, Python loop"]["plant.q"]
    print(f"{scenario['name']} J = {inertia} kg.m2, {steps} macro steps of {step} s, {args.rounds} interleaved rounds "
          f"(median, range):")
    for name, values in times.items():
        median = statistics.median(values)
        difference = float(np.max(np.abs(results[name]["plant.q"] - reference)))
        print(f"  {name:34s} {median:8.3f} s ({min(values):.3f}-{max(values):.3f})  {median / steps * 1e6:8.1f} us/step"
              f"  max|q - q_CS| = {difference:.2e} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
