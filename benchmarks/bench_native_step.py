"""The native twins' stepping alone: the closed loop PHDController_native -> ArmPlant_native stepped from a small C
host (benchmarks/native_step_harness.c: instances reset between runs, as a sweep does), CPU time per macro step
[ns], median (range) over interleaved rounds, for this tree's twins and any other builds given (e.g. main's), and
whether their outputs are equal bit for bit (a hash of every output of every step).

    python benchmarks/bench_native_step.py [--rounds 5] [--runs 1000] [--steps 1000] [--against DIR ...]

DIR: a folder with another build's PHDController_native.fmu and ArmPlant_native.fmu (`PYTHONPATH=/work/main
python -m cosim.cli build --native --out DIR`). Scenarios: 0 bench_sweep.py's loop (no gravity, 1 ms delay,
encoder and noise), 1 gravity and friction with a delay off the step grid, 2 the ideal actuator with a delay and
noise, 3 the ideal actuator without delay or encoder, 4 an overdamped actuator (16 substeps per step).
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SCENARIOS = {0: "bench_sweep loop", 1: "gravity, delay off grid", 2: "ideal actuator, delay, noise",
             3: "ideal actuator, no delay", 4: "overdamped actuator"}
# the value references native_step_harness.c uses (checked against each build's model description)
HARNESS_VRS = {"ArmPlant_native": {"tau_cmd": 0, "q": 2, "qd": 3, "q_meas": 4, "qd_meas": 5, "tau_act": 6, "J": 7,
                                   "mgl": 8, "b_visc": 9, "sea_wn": 10, "sea_zeta": 11, "sea_delay": 12, "q0": 13,
                                   "qd0": 14, "enc_res": 15, "noise_std": 16, "seed": 17},
               "PHDController_native": {"q_des": 0, "q": 2, "qd": 3, "tau": 4, "law": 5, "k": 6, "beta": 7,
                                        "delta": 8, "nu": 9, "b": 10, "wc": 11}}


def unpacked(fmu: Path, into: Path) -> tuple[str, str]:
    """(linux64 binary, GUID) of an FMU unzipped into `into`; SystemExit when its value references are not the
    harness's."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(into)
    root = ElementTree.parse(into / "modelDescription.xml").getroot()
    identifier = root.find("CoSimulation").get("modelIdentifier")
    declared = {v.get("name"): int(v.get("valueReference")) for v in root.iter("ScalarVariable")}
    wrong = {name: vr for name, vr in HARNESS_VRS[identifier].items() if declared.get(name) != vr}
    if wrong:
        raise SystemExit(f"{fmu}: value references {wrong} are not those of benchmarks/native_step_harness.c")
    return str(into / "binaries" / "linux64" / f"{identifier}.so"), root.get("guid")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--runs", type=int, default=1000, help="runs per measurement (instances reset between)")
    parser.add_argument("--steps", type=int, default=1000, help="macro steps of 1 ms per run")
    parser.add_argument("--against", nargs="*", default=[], type=Path, help="folders of other builds")
    parser.add_argument("--scenarios", nargs="*", type=int, default=list(SCENARIOS), choices=list(SCENARIOS))
    args = parser.parse_args(argv)
    for folder in args.against:
        for name in ("PHDController_native.fmu", "ArmPlant_native.fmu"):
            if not (folder / name).is_file():
                print(f"--against {folder}: no {name} there (build one with `phd-cosim build --native --out "
                      f"{folder}`)", file=sys.stderr)
                return 2

    from cosim.fmus.choose import build_fmus

    with tempfile.TemporaryDirectory(prefix="bench_native_step_") as tmp:
        tmp = Path(tmp)
        here = build_fmus(tmp / "this_tree", "native")
        builds = {"this tree": (Path(here["plant"]), Path(here["controller"]))}
        for folder in args.against:
            builds[str(folder)] = (folder / "ArmPlant_native.fmu", folder / "PHDController_native.fmu")
        harness = tmp / "native_step_harness"
        subprocess.run(["gcc", "-O2", "-I", str(ROOT / "fmu_src" / "native" / "common"), "-o", str(harness),
                        str(ROOT / "benchmarks" / "native_step_harness.c"), "-ldl"], check=True)
        commands = {}
        for i, (label, (plant, controller)) in enumerate(builds.items()):
            plant_so, plant_guid = unpacked(plant, tmp / f"b{i}" / "plant")
            ctrl_so, ctrl_guid = unpacked(controller, tmp / f"b{i}" / "ctrl")
            commands[label] = [str(harness), plant_so, plant_guid, ctrl_so, ctrl_guid, str(args.runs),
                               str(args.steps)]
        times = {(s, label): [] for s in args.scenarios for label in builds}
        hashes = {(s, label): set() for s in args.scenarios for label in builds}
        for _ in range(args.rounds):
            for s in args.scenarios:
                for label, command in commands.items():  # interleaved: a busy machine slows every build alike
                    ns, digest = subprocess.run(command + [str(s)], check=True, capture_output=True,
                                                text=True).stdout.split()
                    times[s, label].append(float(ns))
                    hashes[s, label].add(digest)
    print(f"CPU time per macro step of the native closed loop [ns], median (range) over {args.rounds} interleaved "
          f"rounds of {args.runs} runs x {args.steps} steps\n")
    print("| scenario | " + " | ".join(builds) + " | outputs |")
    print("|---|" + "---|" * len(builds) + "---|")
    for s in args.scenarios:
        cells = []
        for label in builds:
            values = times[s, label]
            cells.append(f"{statistics.median(values):.0f} ({min(values):.0f}-{max(values):.0f})")
        digests = set().union(*(hashes[s, label] for label in builds))
        same = "equal bit for bit" if len(digests) == 1 else f"DIFFER ({len(digests)} hashes)"
        print(f"| {s} {SCENARIOS[s]} | " + " | ".join(cells) + f" | {same} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
