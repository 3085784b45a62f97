"""Sweep throughput: runs per second serially in one process, on a dask LocalCluster of 1 and of 2 single-threaded
worker processes (127.0.0.1), and the scheduling overhead: the share of the workers' time not spent in runs
(1 - sum of the runs' wall times / (workers x elapsed)), which also counts load imbalance at the end.

    python benchmarks/bench_sweep.py [--runs 96] [--stop-time 1.0] [--fmus native|python]

Runs: T.4's PHD and PD on the hardware-like loop (1 ms step). Goal on 2 idle cores: 2 workers >= 1.7x 1 worker,
overhead under 5 %. The clusters are started before the clock starts (and warmed up by one sweep); the FMUs
are built once. --fmus native (default): the C twins, what sweeps use when gcc builds them.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def spec(runs: int, stop_time: float, fmus: str) -> dict:
    inertias = np.geomspace(0.1, 2.0, runs // 2).tolist()
    return {"name": "bench", "kind": "sweep", "system": "standard_loop", "source": "bench_sweep.py", "fmus": fmus,
            "controllers": {"PHD": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05},
                            "PD": {"law": 2, "k": 30.0, "b": 1.83}},
            "start_values": {"ctrl": {"wc": 120.0}, "plant": {"noise_std": 2e-5, "seed": 1, "enc_res": 4.79e-5}},
            "simulation": {"stop_time": stop_time, "step": 0.001},
            "parameters": {"grid": {"controller": ["PHD", "PD"], "plant.J": inertias}},
            "metrics": ["stable", "overshoot_pct", "max_abs_torque", "energy_J"]}


def measure(data: dict, fmus: dict, out: Path, workers: int | None) -> dict:
    from cosim.sweep.engine import run_sweep
    from cosim.sweep.store import read_results

    if workers is None:
        summary = run_sweep(data, out, serial=True, progress=False, fmus=fmus)
    else:
        from distributed import LocalCluster

        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster:
            run_sweep(data, out / "warm", scheduler=cluster.scheduler_address, progress=False, fmus=fmus)
            summary = run_sweep(data, out, scheduler=cluster.scheduler_address, progress=False, fmus=fmus)
    table = read_results(out)
    busy = float(np.sum(table["wall_time_s"]))
    return {"seconds": summary["seconds"], "rate": summary["runs"] / summary["seconds"],
            "overhead": 1.0 - busy / ((workers or 1) * summary["seconds"]), "batch": summary["batch_size"],
            "run_s": busy / summary["runs"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=96)
    parser.add_argument("--stop-time", type=float, default=1.0)
    parser.add_argument("--fmus", choices=["native", "python"], default="native",
                        help="the C twins (what sweeps use when gcc builds them) or the pythonfmu FMUs")
    args = parser.parse_args()
    from cosim.sweep.plan import loop_fmus

    with tempfile.TemporaryDirectory() as tmp:
        fmus = loop_fmus(args.fmus, Path(tmp) / "fmu")
        data = spec(args.runs, args.stop_time, args.fmus)
        rows = {}
        for label, workers in (("serial", None), ("1 worker", 1), ("2 workers", 2)):
            rows[label] = measure(data, fmus, Path(tmp) / label.replace(" ", "_"), workers)
    print(f"{args.runs} runs of {args.stop_time:g} s (1 ms step), T.4 PHD and PD on the hardware-like loop, "
          f"{args.fmus} FMUs")
    print("| engine | runs/s | elapsed [s] | mean run [ms] | runs per task | overhead |")
    print("|---|---|---|---|---|---|")
    for label, r in rows.items():
        print(f"| {label} | {r['rate']:.2f} | {r['seconds']:.2f} | {1e3 * r['run_s']:.1f} | {r['batch']} | "
              f"{100 * r['overhead']:.1f} % |")
    print(f"2 workers / 1 worker: {rows['2 workers']['rate'] / rows['1 worker']['rate']:.2f} (goal >= 1.7 on 2 idle "
          f"cores); 1 worker / serial: {rows['1 worker']['rate'] / rows['serial']['rate']:.2f}")


if __name__ == "__main__":
    main()
