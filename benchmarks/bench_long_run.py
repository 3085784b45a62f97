"""A long run: 10^6 macro steps (1000 s at 1 ms) of the closed loop, recording every 10th step. Prints the
resident memory and the cost per step every 10^5 steps, then the growth and the last/first cost ratio.

    python benchmarks/bench_long_run.py [--steps 1000000] [--runs 2000] [--csv-rows 1000000] [--only long|runs|csv]
                                        [--no-reuse]

Also: 2000 short runs of the standard loop in one process (resident memory growth, goal under 10 MB, and the slave
classes and sys.path entries left behind; --no-reuse instantiates every run's FMUs afresh instead of reusing the
previous run's reset instances, to show what reuse saves) and the peak memory of writing a 10^6-row CSV (goal under
2x the table). Goals of the long run: memory grows by less than 20 MB, the cost per step stays flat.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace

import numpy as np

from cosim.master.observers import Observer
from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.fmus.build import build_controller
from cosim.fmus.plant_build import build_plant

H = 1e-3
CTRL = {"q_des": 1.0, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PLANT = {"J": 0.187, "enc_res": 4.79e-5, "noise_std": 2e-5, "seed": 1}


def resident_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def many_runs(runs: int, reuse: bool = True) -> None:
    """`runs` short runs (0.1 s, 100 steps) of the standard loop in one process: resident memory after each
    tenth of them, and the growth per run (goal: under 10 MB for 2000 runs). reuse: SimulationConfig's
    reuse_instances (pythonfmu instances reset and reused across runs)."""
    import gc
    import sys

    with tempfile.TemporaryDirectory() as build:
        system = standard_closed_loop(build_controller(build), build_plant(build), CTRL, PLANT)
        config = SimulationConfig(stop_time=0.1, step=H, progress=False, reuse_instances=reuse)
        for _ in range(20):  # warm-up: caches, first imports, extracted FMUs
            simulate(system, config)
        # and the compiled loop's one-time load (numba, ~120 MB): loop='auto' would switch to it after a few hundred
        # of these runs had paid its start-up (cosim.master.compiled_loop.pays_off), a step, not a growth per run
        simulate(system, replace(config, loop="compiled"))
        gc.collect()
        base, classes, path = resident_mb(), slave_classes(), len(sys.path)
        for k in range(1, runs + 1):
            simulate(system, config)
            if k % max(1, runs // 10) == 0:
                gc.collect()
                print(f"{k:>6d} runs  {resident_mb():7.1f} MB", flush=True)
        growth = resident_mb() - base
        print(f"{runs} runs ({'reusing reset instances' if reuse else 'fresh instances every run'}): resident memory "
              f"{growth:+.1f} MB ({growth * 1024 / runs:.1f} kB per run; goal: under 10 MB for 2000 runs); "
              f"{slave_classes() - classes:+d} slave classes, {len(sys.path) - path:+d} sys.path entries")


def slave_classes() -> int:
    """Class objects named like the two slaves (pythonfmu 0.7.0 leaks a new one per fmi2Instantiate)."""
    import gc

    gc.collect()
    return sum(1 for o in gc.get_objects() if isinstance(o, type) and o.__name__ in ("PHDController", "ArmPlant"))


def csv_peak(rows: int) -> None:
    """Peak Python memory (tracemalloc) while writing a `rows`-row table of the standard loop's 7 columns as CSV,
    against the table's own size (goal: under 2x)."""
    import tracemalloc

    from cosim.formats.results import write_csv

    names = ["time"] + [f"c{k}" for k in range(6)]
    table = np.zeros(rows, dtype=[(n, np.float64) for n in names])
    table["time"] = np.arange(rows) * H
    for k, n in enumerate(names[1:]):
        table[n] = np.sin(np.arange(rows) * (k + 1) * 1e-3)
    with tempfile.TemporaryDirectory() as folder:
        tracemalloc.start()
        write_csv(table, f"{folder}/r.csv")
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        size = os.path.getsize(f"{folder}/r.csv")
    print(f"CSV of {rows} rows: file {size / 2 ** 20:.1f} MB, table {table.nbytes / 2 ** 20:.1f} MB, peak while "
          f"writing {peak / 2 ** 20:.1f} MB = {peak / table.nbytes:.2f} x the table (goal < 2)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--runs", type=int, default=2000, help="short runs in one process for the memory check")
    parser.add_argument("--csv-rows", type=int, default=1_000_000, help="rows of the CSV peak-memory check")
    parser.add_argument("--only", choices=["long", "runs", "csv"], help="run one of the three checks")
    parser.add_argument("--no-reuse", action="store_true", help="short runs: fresh FMU instances every run")
    options = parser.parse_args()
    if options.only in (None, "runs"):
        many_runs(options.runs, reuse=not options.no_reuse)
    if options.only in (None, "csv"):
        csv_peak(options.csv_rows)
    if options.only not in (None, "long"):
        return
    steps = options.steps
    chunk = max(1, steps // 10)
    samples = []  # (steps done, seconds, MB)

    def sample(done, t):
        samples.append((done, time.perf_counter(), resident_mb()))
        if len(samples) > 1:
            (n0, t0, _), (n1, t1, mb) = samples[-2], samples[-1]
            print(f"{n1:>9d} steps  {mb:7.1f} MB  {(t1 - t0) / (n1 - n0) * 1e6:6.2f} us/step", flush=True)

    with tempfile.TemporaryDirectory() as build:
        system = standard_closed_loop(build_controller(build), build_plant(build), CTRL, PLANT)
        config = SimulationConfig(stop_time=steps * H, step=H, record_every=10, progress=False)
        def baseline(done, t):  # once, right after the start, so the growth covers the whole run
            if not samples:
                sample(done, t)

        result = simulate(system, config, observers=[Observer(1000, baseline), Observer(chunk, sample)])
    costs = [(b[1] - a[1]) / (b[0] - a[0]) for a, b in zip(samples[1:], samples[2:])]
    print(f"{len(result)} rows recorded; memory from step 1000 to the end: {samples[-1][2] - samples[0][2]:+.1f} MB "
          f"(goal < 20 MB; the result table itself is {result.nbytes / 2 ** 20:.1f} MB)")
    first, last = np.median(costs[:3]), np.median(costs[-3:])
    print(f"cost per step, median of the last three chunks / of the first three = {last / first:.3f} "
          "(flat: close to 1)")


if __name__ == "__main__":
    main()
