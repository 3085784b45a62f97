"""Sweep throughput: runs per second serially in one process, on a dask LocalCluster of 1 and of 2 single-threaded
worker processes (127.0.0.1), and the scheduling overhead: the share of the workers' time not spent in runs
(1 - sum of the runs' wall times / (workers x elapsed)), which also counts the client's set-up, the final table
and load imbalance at the end.

    python benchmarks/bench_sweep.py [--runs 2000] [--stop-time 1.0] [--rounds 3] [--load] [--fmus native|python]
                                     [--serial-only]

Runs: T.4's PHD and PD on the hardware-like loop (1 ms step). Each round measures the three engines one after the
other (interleaved), and the table gives the median and the range (min-max) over the rounds. Goal on 2 idle
cores: 2 workers >= 1.8x 1 worker (issue 22), overhead under 5 %. Each cluster is started as the product starts
its own (cosim.sweep.local_cluster), only for its own measurement, before the clock starts, and warmed up by a short
sweep; the FMUs are built once. --load also measures every engine with one core kept busy by a process the
benchmark starts (and stops by its PID), and prints both tables. --fmus native (default): the C twins, what sweeps
use when gcc builds them. Below the table: where a serial run's time goes (instantiate, initialize,
step, metrics, end, the runner and the engine around the runs), measured by perf_counter stamps in each run
(cosim.master.prepared_run.time_spent). PHD_COSIM_PREPARED_RUNS=0 measures the old path (a fresh simulate() per run).
"""
from __future__ import annotations

import argparse
import contextlib
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

WARM_RUNS = 200  # the sweep that warms a new cluster up (every worker runs some), not timed


def spec(runs: int, stop_time: float, fmus: str) -> dict:
    inertias = np.geomspace(0.1, 2.0, runs // 2).tolist()
    return {"name": "bench", "kind": "sweep", "system": "standard_loop", "source": "bench_sweep.py", "fmus": fmus,
            "controllers": {"PHD": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05},
                            "PD": {"law": 2, "k": 30.0, "b": 1.83}},
            "start_values": {"ctrl": {"wc": 120.0}, "plant": {"noise_std": 2e-5, "seed": 1, "enc_res": 4.79e-5}},
            "simulation": {"stop_time": stop_time, "step": 0.001},
            "parameters": {"grid": {"controller": ["PHD", "PD"], "plant.J": inertias}},
            "metrics": ["stable", "overshoot_pct", "max_abs_torque", "energy_J"]}


def measure(data: dict, fmus: dict, out: Path, scheduler: str | None, workers: int) -> dict:
    """One sweep into `out`: serially in this process (scheduler None) or on the cluster at `scheduler`."""
    from cosim.sweep.engine import run_sweep
    from cosim.sweep.store import read_results

    from cosim.master.prepared_run import time_spent
    from cosim.sweep.engine import transfer_spent

    time_spent(clear=True)
    transfer_spent(clear=True)
    if scheduler is None:
        summary = run_sweep(data, out, serial=True, progress=False, fmus=fmus)
    else:
        summary = run_sweep(data, out, scheduler=scheduler, progress=False, fmus=fmus)
    table = read_results(out)
    busy = float(np.sum(table["wall_time_s"]))
    spent = time_spent(clear=True) if scheduler is None else {}  # the runs of this process (serial) only
    return {"seconds": summary["seconds"], "rate": summary["runs"] / summary["seconds"],
            "overhead": 1.0 - busy / (workers * summary["seconds"]), "batch": summary["batch_size"],
            "run_s": busy / summary["runs"], "spent": spent, "runs": summary["runs"],
            "transfer": transfer_spent(clear=True)}


PHASE_NAMES = {"instances": "instantiate + plan (fresh runs only)", "initialize": "setup, start values, initialize",
               "step": "step (kernel, rows written)", "record": "record: the rows made a table",
               "keep": "metrics (the runner's keep)", "end": "end: terminate + reset (or free)"}


def phases(measurements: list[dict]) -> str:
    """Where a serial run's time goes, measured (perf_counter stamps of cosim.master.prepared_run, the runs' wall
    times and the sweep's elapsed time), median over the rounds [us per run]."""
    rows = {}
    for m in measurements:
        spent, runs = m["spent"], m["runs"]
        if not spent.get("runs"):
            return "(no prepared runs measured: PHD_COSIM_PREPARED_RUNS=0?)"
        per = {PHASE_NAMES[k]: spent.get(k, 0.0) / spent["runs"] for k in PHASE_NAMES}
        inside = sum(per.values())
        per["runner: values, row (outside the master)"] = m["run_s"] - inside
        per["engine: batches, store, results table"] = m["seconds"] / runs - m["run_s"]
        for name, value in per.items():
            rows.setdefault(name, []).append(value)
    total = sum(statistics.median(v) for v in rows.values())
    lines = ["| where a serial run's time goes | us per run | share [%] |", "|---|---|---|"]
    for name, values in rows.items():
        lines.append(f"| {name} | {spread([1e6 * v for v in values], '.0f')} | "
                     f"{100 * statistics.median(values) / total:.0f} |")
    stepping = statistics.median(rows[PHASE_NAMES["step"]]) / total
    lines += ["", f"- the kernel's stepping: {100 * stepping:.0f} % of a serial run's time   [goal >= 50 %]"]
    return "\n".join(lines)


def transfers(results: dict) -> str:
    """The trip of the cluster's rows, per run (median over the rounds): the worker packing them, the client fetching
    (its gathers) and storing them (buffer, part files) [us] (cosim.sweep.engine.transfer_spent)."""
    lines = ["| transfer to the client, per run | pack (worker) [us] | fetch (client) [us] | store (client) [us] |",
             "|---|---|---|---|"]
    for label, ms in results.items():
        if label == "serial":
            continue
        per = {k: [m["transfer"].get(k, 0.0) / max(1, m["transfer"].get("runs", 0)) * 1e6 for m in ms]
               for k in ("pack", "fetch", "store")}
        lines.append(f"| {label} | {spread(per['pack'], '.1f')} | {spread(per['fetch'], '.1f')} | "
                     f"{spread(per['store'], '.1f')} |")
    return "\n".join(lines)


def rounds(data: dict, warm: dict, fmus: dict, folder: Path, engines: dict, count: int) -> dict:
    """{engine: [measurement per round]}, the engines interleaved within each round. engines: {label: workers,
    None for serial}. Each cluster lives only while it is measured, started as `phd-cosim sweep --workers N`
    starts its own (cosim.sweep.local_cluster) and warmed up by the sweep `warm` before the clock starts: a second,
    idle cluster's periodic work (5-9 % of a core for 2 workers) would otherwise come out of the measured one's
    cores, on 2 workers, and out of the spare core on 1."""
    from cosim.sweep.local_cluster import local_cluster

    results: dict = {label: [] for label in engines}
    for r in range(count):
        for label, workers in engines.items():
            out = folder / f"{label.replace(' ', '_')}-{r}"
            if workers is None:
                results[label].append(measure(data, fmus, out, None, 1))
                continue
            with local_cluster(workers, dashboard=False) as cluster:
                measure(warm, fmus, folder / f"warm-{label.replace(' ', '_')}-{r}", cluster.scheduler_address,
                        workers)  # the workers' imports, FMUs, numba cache
                results[label].append(measure(data, fmus, out, cluster.scheduler_address, workers))
    return results


def spread(values: list[float], form: str) -> str:
    return f"{format(statistics.median(values), form)} ({format(min(values), form)}-{format(max(values), form)})"


def table(results: dict, state: str, runs: int) -> str:
    lines = [f"### {state}: {runs} runs per sweep, median (range) over {len(results['serial'])} rounds", "",
             "| engine | runs/s | elapsed [s] | mean run [ms] | runs per task | overhead [%] |",
             "|---|---|---|---|---|---|"]
    for label, ms in results.items():
        lines.append(f"| {label} | {spread([m['rate'] for m in ms], '.1f')} | "
                     f"{spread([m['seconds'] for m in ms], '.2f')} | {spread([1e3 * m['run_s'] for m in ms], '.1f')} | "
                     f"{ms[0]['batch']} | {spread([100 * m['overhead'] for m in ms], '.1f')} |")
    rate = {label: statistics.median(m["rate"] for m in ms) for label, ms in results.items()}
    lines += ["", f"- serial: {rate['serial']:.0f} runs/s on one core   [goal >= 1500 on the native FMUs]"]
    if "2 workers" not in results:  # --serial-only
        return "\n".join(lines + ["", phases(results["serial"])])
    pairs = [results["2 workers"][k]["rate"] / results["1 worker"][k]["rate"] for k in range(len(results["serial"]))]
    lines += ["", transfers(results)]
    lines += ["", f"- 2 workers / 1 worker = {rate['2 workers'] / rate['1 worker']:.2f} (per round: "
                  f"{min(pairs):.2f}-{max(pairs):.2f})   [goal >= 1.8 on 2 idle cores]",
              f"- 1 worker / serial = {rate['1 worker'] / rate['serial']:.2f}",
              f"- overhead, 2 workers = {statistics.median(100 * m['overhead'] for m in results['2 workers']):.1f} %"
              "   [goal < 5 %]", "", phases(results["serial"]),
              "", "(the transfer to the client is also in the workers' overhead: the share of their time not in runs)"]
    return "\n".join(lines)


@contextlib.contextmanager
def one_core_busy():
    """A process spinning on one core for the duration, stopped by its PID."""
    load = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        yield
    finally:
        load.kill()
        load.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--stop-time", type=float, default=1.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--load", action="store_true",
                        help="also measure with one core kept busy by a load process, and print both tables")
    parser.add_argument("--fmus", choices=["native", "python"], default="native",
                        help="the C twins (what sweeps use when gcc builds them) or the pythonfmu FMUs")
    parser.add_argument("--serial-only", action="store_true", help="measure the serial engine only (no clusters)")
    args = parser.parse_args()
    from cosim.fmus.choose import loop_fmus

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        fmus = loop_fmus(args.fmus, folder / "fmu")
        data = spec(args.runs, args.stop_time, args.fmus)
        warm = spec(min(WARM_RUNS, args.runs), args.stop_time, args.fmus)
        measure(data, fmus, folder / "warm-serial", None, 1)  # this process's imports, FMUs, numba cache
        engines = {"serial": None} if args.serial_only else {"serial": None, "1 worker": 1, "2 workers": 2}
        print(f"{args.stop_time:g} s runs (1 ms step), T.4 PHD and PD on the hardware-like loop, {args.fmus} FMUs\n")
        print(table(rounds(data, warm, fmus, folder / "idle", engines, args.rounds), "no added load", args.runs),
              flush=True)
        if args.load:
            with one_core_busy():
                print("\n" + table(rounds(data, warm, fmus, folder / "load", engines, args.rounds),
                                   "one core kept busy by a load process", args.runs), flush=True)


if __name__ == "__main__":
    main()
