"""A long run: 10^6 macro steps (1000 s at 1 ms) of the closed loop, recording every 10th step. Prints the
resident memory and the cost per step every 10^5 steps, then the growth and the last/first cost ratio.

    python benchmarks/bench_long_run.py [--steps 1000000]

Goals: memory grows by less than 20 MB, the cost per step stays flat.
"""
from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from cosim.execution import Observer, SimulationConfig, simulate
from cosim.scenarios.standard_loop import standard_closed_loop
from fmu_src.build import build_controller
from plants.build import build_plant

H = 1e-3
CTRL = {"q_des": 1.0, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
PLANT = {"J": 0.187, "enc_res": 4.79e-5, "noise_std": 2e-5, "seed": 1}


def resident_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    steps = parser.parse_args().steps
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
