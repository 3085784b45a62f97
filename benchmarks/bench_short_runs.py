"""Short runs from the shell: whole-process wall time and peak memory of `phd-cosim simulate X.fmu --stop-time 1`
against `fmpy simulate X.fmu --stop-time 1` on the same FMU, and of `phd-cosim simulate examples/standard_loop.yaml`.

    python benchmarks/bench_short_runs.py [--rounds 5] [--load]

FMUs: the project's ArmPlant.fmu (pythonfmu) and ArmPlant_native.fmu (its C twin), built into a temporary folder
with `python -m cosim.cli build [--native]`, and StairFmu.fmu, the C test FMU of tests/support/fmus/stair_fmu (an
Integer output, a 0.2 s step), compiled here with gcc. Each tool writes its CSV to a temporary file (--out /
--output-file), so printing does not dominate. Each child is started as `python -m cosim.cli ...` (this source
tree, PYTHONPATH) or `python -m fmpy.cli ...` (what the `fmpy` command runs) and timed from start to exit; its
peak resident memory is the child's ru_maxrss and its CPU time ru_utime + ru_stime (os.wait4): CPU time is
less disturbed than wall time by other processes on the machine. The rounds interleave every command; the tables give
the median and the range (min-max) over the rounds and the ratio of medians with the goal in brackets
(issue 22: phd-cosim <= 1.3x fmpy per FMU, the system file under 0.5 s).

Python writes no bytecode when PYTHONDONTWRITEBYTECODE is set (as on this machine): an installed package has its
.pyc files from `pip install`, a source tree run that way compiles every module on every start. So the children
run without it, after one unmeasured warm-up round that writes the .pyc files (and fills numba's cache, if a run
used it). --load measures the same again with one core kept busy by a process this script starts and stops by its
PID, and prints both tables.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOAL_RATIO = 1.3   # phd-cosim / fmpy, whole process, per FMU
GOAL_SYSTEM_S = 0.5  # phd-cosim simulate examples/standard_loop.yaml, whole process [s]


def child_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def build_fmus(folder: Path) -> dict[str, Path]:
    """{label: FMU path}: the project's FMUs (both kinds) and the stair test FMU."""
    for extra in ([], ["--native"]):
        subprocess.run([sys.executable, "-m", "cosim.cli", "build", "--out", str(folder), *extra], check=True,
                       env=child_env(), stdout=subprocess.DEVNULL)
    source = ROOT / "tests" / "support" / "fmus" / "stair_fmu"
    library = folder / "StairFmu.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-I", str(ROOT / "fmu_src" / "native" / "common"), "-o",
                    str(library), str(source / "stair_fmu.c")], check=True)
    stair = folder / "StairFmu.fmu"
    with zipfile.ZipFile(stair, "w") as fmu:
        fmu.write(source / "modelDescription.xml", "modelDescription.xml")
        fmu.write(library, "binaries/linux64/StairFmu.so")
    return {"ArmPlant.fmu (pythonfmu)": folder / "ArmPlant.fmu",
            "ArmPlant_native.fmu (C twin)": folder / "ArmPlant_native.fmu",
            "StairFmu.fmu (C test FMU)": stair}


def commands(fmus: dict[str, Path], system: Path, out: Path) -> dict[tuple[str, str], list[str]]:
    """{(case, tool): argv}."""
    py = sys.executable
    table = {}
    for label, fmu in fmus.items():
        table[(label, "phd-cosim")] = [py, "-m", "cosim.cli", "simulate", str(fmu), "--stop-time", "1", "--quiet",
                                       "--out", str(out / "cosim.csv")]
        table[(label, "fmpy")] = [py, "-m", "fmpy.cli", "simulate", str(fmu), "--stop-time", "1",
                                  "--output-file", str(out / "fmpy.csv")]
    table[("examples/standard_loop.yaml", "phd-cosim")] = [py, "-m", "cosim.cli", "simulate", str(system), "--quiet",
                                                           "--out", str(out / "system.csv")]
    return table


def run_once(argv: list[str], cwd: Path) -> tuple[float, float, float]:
    """(wall time [s], peak RSS [MB], CPU time user + system [s]) of one child process, which must succeed."""
    started = time.perf_counter()
    child = subprocess.Popen(argv, cwd=cwd, env=child_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - started
    child.returncode = os.waitstatus_to_exitcode(status)
    error = child.stderr.read().decode(errors="replace")
    child.stderr.close()
    if child.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited {child.returncode}: {error.strip()}")
    return wall, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def measure(table: dict, rounds: int, cwd: Path) -> dict:
    """{key: [(wall, rss, cpu) per round]}, every command once per round (interleaved)."""
    results: dict = {key: [] for key in table}
    for _ in range(rounds):
        for key, argv in table.items():
            results[key].append(run_once(argv, cwd))
    return results


def _spread(values: list[float], fmt: str) -> str:
    return f"{format(statistics.median(values), fmt)} ({format(min(values), fmt)}-{format(max(values), fmt)})"


def report(results: dict, title: str, rounds: int) -> str:
    lines = [f"**{title}**: whole process, median (range) over {rounds} rounds; CPU = user + system time of the "
             "child (less sensitive than wall time to other processes on the machine)", "",
             "| run | phd-cosim wall s | fmpy wall s | phd-cosim CPU s | fmpy CPU s | phd-cosim MB | fmpy MB | "
             "wall ratio [goal] | CPU ratio |",
             "|---|---|---|---|---|---|---|---|---|"]
    cases = list(dict.fromkeys(case for case, _ in results))
    for case in cases:
        ours = results[(case, "phd-cosim")]
        theirs = results.get((case, "fmpy"))
        wall, rss, cpu = ([r[k] for r in ours] for k in range(3))
        if theirs:
            f_wall, f_rss, f_cpu = ([r[k] for r in theirs] for k in range(3))
            ratio = statistics.median(wall) / statistics.median(f_wall)
            cpu_ratio = statistics.median(cpu) / statistics.median(f_cpu)
            lines.append(f"| {case} | {_spread(wall, '.3f')} | {_spread(f_wall, '.3f')} | {_spread(cpu, '.3f')} | "
                         f"{_spread(f_cpu, '.3f')} | {_spread(rss, '.0f')} | {_spread(f_rss, '.0f')} | "
                         f"{ratio:.2f} [<= {GOAL_RATIO}] | {cpu_ratio:.2f} |")
        else:
            lines.append(f"| {case} | {_spread(wall, '.3f')} | - | {_spread(cpu, '.3f')} | - | {_spread(rss, '.0f')} | "
                         f"- | {statistics.median(wall):.3f} s [< {GOAL_SYSTEM_S} s] | - |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--load", action="store_true",
                        help="also measure with one core kept busy by a load process, and print both tables")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-short-") as tmp:
        folder = Path(tmp)
        fmus = build_fmus(folder / "build" / "fmu")
        system = folder / "examples" / "standard_loop.yaml"  # the example, its ../build/fmu paths in this folder
        system.parent.mkdir()
        system.write_text((ROOT / "examples" / "standard_loop.yaml").read_text())
        out = folder / "out"
        out.mkdir()
        table = commands(fmus, system, out)
        measure(table, 1, folder)  # warm-up: .pyc files written, caches filled
        print("Children run without PYTHONDONTWRITEBYTECODE after one unmeasured warm-up round: both tools start from "
              ".pyc files, as installed with pip.\n", flush=True)
        print(report(measure(table, args.rounds, folder), "no added load", args.rounds), flush=True)
        if args.load:
            load = subprocess.Popen([sys.executable, "-c", "while True: pass"])
            try:
                print("\n" + report(measure(table, args.rounds, folder), "one core kept busy by a load process",
                                    args.rounds), flush=True)
            finally:
                load.kill()
                load.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
