"""What the pythonfmu FMUs' own Python costs per step, without the master and pythonfmu's C layer: the slave classes
(plants/ArmPlant/arm_plant.py, fmu_src/phd_controller.py) called directly on bench_sweep.py's T.4 PHD settings
(noise and quantization on, velocity low-pass on, 1 ms delay, 1 ms step), in us per call, best of 7 repeats.

    python benchmarks/bench_python_fmu_step.py [--against OTHER_CHECKOUT] [--rounds 3]

--against times the same calls on another checkout (e.g. /work/main) in its own process, interleaved round by round,
and prints both and their ratio (median and range over the rounds).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONTROLLER = {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PLANT = {"noise_std": 2e-5, "seed": 1, "enc_res": 4.79e-5, "J": 0.3}


def slaves(tree: Path):
    """A controller and a plant of `tree`, initialized with the settings above (plumbing imported as the FMUs do)."""
    sys.path[:0] = [str(tree / "plants" / "ArmPlant"), str(tree / "fmu_src")]
    import fmi2_plumbing
    sys.modules["ArmPlant_fmi2_plumbing"] = sys.modules["PHDController_fmi2_plumbing"] = fmi2_plumbing
    from arm_plant import ArmPlant
    from phd_controller import PHDController
    ctrl, plant = PHDController(instance_name="ctrl"), ArmPlant(instance_name="plant")
    for slave, values in ((ctrl, CONTROLLER), (plant, PLANT)):
        refs = {v.name: v.value_reference for v in slave.vars.values()}
        for name, value in values.items():
            (slave.set_integer if isinstance(value, int) else slave.set_real)([refs[name]], [value])
        slave.exit_initialization_mode()
    return ctrl, plant


def timings(tree: Path) -> dict:
    ctrl, plant = slaves(tree)
    clock = {"t": 0.0, "n": 0}

    def plant_step():  # a command that changes every step, as in closed loop: the delay line gets an entry each step
        clock["n"] += 1
        plant.set_real([0], [0.5 + 1e-3 * (clock["n"] % 97)])
        plant.do_step(clock["t"], 1e-3)
        clock["t"] += 1e-3

    calls = {"plant set_real (1) + do_step": plant_step,
             "controller do_step": lambda: ctrl.do_step(0.0, 1e-3),
             "get_real (2 outputs)": lambda: plant.get_real([4, 5]),
             "set_real (2 inputs)": lambda: ctrl.set_real([2, 3], [0.1, 0.2])}
    number = 20000
    return {name: 1e6 * min(timeit.repeat(call, number=number, repeat=7)) / number for name, call in calls.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", type=Path, help="another checkout to time the same way, interleaved")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--tree", type=Path, help=argparse.SUPPRESS)  # one measurement, as JSON (the subprocesses)
    args = parser.parse_args()
    if args.tree:
        print(json.dumps(timings(args.tree)))
        return
    trees = {"this checkout": ROOT} | ({"against": args.against.resolve()} if args.against else {})
    results: dict = {label: [] for label in trees}
    for _ in range(args.rounds):
        for label, tree in trees.items():
            out = subprocess.run([sys.executable, __file__, "--tree", str(tree)], check=True, capture_output=True,
                                 text=True, env={**os.environ, "PYTHONPATH": str(tree)})
            results[label].append(json.loads(out.stdout))
    spread = lambda v: f"{statistics.median(v):.2f} ({min(v):.2f}-{max(v):.2f})"
    header = " | ".join(f"{label} [us]" for label in trees) + (" | against / this" if args.against else "")
    print(f"| call | {header} |\n|---|" + "---|" * (len(trees) + bool(args.against)))
    for name in results["this checkout"][0]:
        cells = [spread([r[name] for r in results[label]]) for label in trees]
        if args.against:
            cells.append(spread([a[name] / b[name] for a, b in zip(results["against"], results["this checkout"])]))
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
