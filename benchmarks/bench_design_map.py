"""The 10^5-run design map of T.4 (examples/t4_design_map_100k.yaml: SEA bandwidth x command delay x arm inertia,
1 s runs of PHD on the hardware-like loop) on a dask LocalCluster of 2 single-threaded worker processes on
127.0.0.1, started and stopped (by PID) by this script; the map drawn into --out.

    python benchmarks/bench_design_map.py [--runs 100000] [--workers 2] [--out out/design_map] [--fmus native]

Prints the elapsed time, runs/s, the per-core rate (runs per second of one worker's run time), the overhead (the
share of the workers' time not in runs), where the client's time goes, and the figure expected on 16 workers
from these measurements (the model is printed with it). --runs N sets a grid of about N runs with the file's
proportions (50 x 40 x 50 for 10^5). The sweep runs exactly as `phd-cosim sweep FILE --scheduler ADDR` runs it
(cosim.sweep.engine.run_sweep on the file as loaded by the command); a warm-up sweep of 8 runs first loads the
FMUs, imports and compiled kernels in the workers, outside the clock.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPEC_FILE = ROOT / "examples" / "t4_design_map_100k.yaml"
AXES = ("plant.J", "plant.sea_delay", "plant.sea_wn")  # the file's grid, slowest first
SHAPE = (50, 40, 50)  # the file's counts
SCHEDULER_S_PER_TASK = 1e-3  # dask's scheduler: about 1 ms of its CPU per task (dask's docs; measured below too)


def grid_counts(runs: int) -> tuple[int, int, int]:
    """Counts of the three axes with the file's proportions whose product is about `runs` (each >= 2)."""
    scale = (runs / math.prod(SHAPE)) ** (1 / 3)
    j, wn = (max(2, round(n * scale)) for n in (SHAPE[0], SHAPE[2]))
    return j, max(2, round(runs / (j * wn))), wn


def design_map_spec(runs: int, fmus: str) -> dict:
    """The example file as `phd-cosim sweep` loads it, with the grid resized to about `runs` runs."""
    import cosim.checks  # noqa: F401 - registers the scenario kinds with the loader
    from cosim.experiments.loader import load_scenario

    spec = load_scenario(SPEC_FILE)
    for name, count in zip(AXES, grid_counts(runs)):
        axis = spec["parameters"]["grid"][name]
        next(iter(v for k, v in axis.items() if k in ("linspace", "logspace")))["count"] = count
    spec["fmus"] = fmus
    return spec


def draw(table: dict, path: Path, panels: int = 4) -> Path:
    """Overshoot over bandwidth x delay where the step settles (grey where not) at `panels` inertias spread over
    the grid (log-spaced, the ends included), each panel titled with its inertia and stable count."""
    from cosim.experiments.design_maps import _edges, map_grid
    from cosim.experiments.figure_files import pyplot
    from cosim.platform.tool_files import output_file

    plt = pyplot()
    inertias = np.unique(table["plant.J"])
    chosen = inertias[np.unique(np.round(np.linspace(0, len(inertias) - 1, min(panels, len(inertias)))).astype(int))]
    figure = {"x": {"parameter": "plant.sea_wn", "scale": 1 / (2 * math.pi)},
              "y": {"parameter": "plant.sea_delay", "scale": 1e3}, "color": "overshoot_pct"}
    grids = {}
    for inertia in chosen:
        mask = table["plant.J"] == inertia
        grids[inertia] = map_grid({name: column[mask] for name, column in table.items()}, figure)
    finite = np.concatenate([g[3][(g[2] == 1.0) & np.isfinite(g[3])] for g in grids.values()])
    vmin, vmax = (float(finite.min()), float(np.percentile(finite, 99))) if len(finite) else (0.0, 1.0)
    fig, axes = plt.subplots(1, len(chosen), figsize=(4.2 * len(chosen), 3.8), squeeze=False, sharey=True)
    mesh = None
    for ax, inertia in zip(axes[0], chosen):
        xs, ys, stable, color = grids[inertia]
        ex, ey = _edges(xs), _edges(ys)
        ax.pcolormesh(ex, ey, np.where(stable == 1.0, np.nan, 1.0), cmap="Greys", vmin=0, vmax=2.5)
        mesh = ax.pcolormesh(ex, ey, np.where(stable == 1.0, color, np.nan), cmap="viridis", vmin=vmin, vmax=vmax)
        known = stable[np.isfinite(stable)]
        if len(known) and 0.0 < known.mean() < 1.0 and min(len(xs), len(ys)) >= 2:
            ax.contour(xs, ys, stable, levels=[0.5], colors="red", linewidths=1.2)
        ax.set_xlabel("SEA torque-loop bandwidth [Hz]")
        ax.set_title(f"J = {inertia:.3g} kg.m2: {int(np.nansum(stable))} of {stable.size} stable", fontsize=9)
    axes[0][0].set_ylabel("command delay [ms]")
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.15, top=0.85, wspace=0.08)  # then the colorbar beside them
    fig.colorbar(mesh, ax=axes[0].tolist(), label="overshoot [%] where stable", fraction=0.03, pad=0.01)
    fig.suptitle(f"T.4 PHD, {len(table['index'])} one-second runs: overshoot where the step stays within 30 % over "
                 "the last 0.2 s (grey: does not; red: boundary)", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    with output_file(path, "wb") as f:  # atomically, like every output
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)
    return path


class ClientClock:
    """Seconds the client spends in the result store (adding batches, writing parts, the final table) and in
    building the plan, measured by wrapping those calls in this process (the code itself is unchanged)."""

    def __init__(self):
        self.seconds: dict[str, float] = {}

    def wrap(self, owner, name: str, label: str) -> None:
        original = getattr(owner, name)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds[label] = self.seconds.get(label, 0.0) + time.perf_counter() - start

        setattr(owner, name, timed)


def scheduler_seconds_per_task(client, tasks: int = 2000) -> float:
    """Wall seconds per task of `tasks` empty tasks through the scheduler and back (what a task costs beyond its
    work, every worker busy)."""
    start = time.perf_counter()
    client.gather(client.map(int, range(tasks), pure=False))
    return (time.perf_counter() - start) / tasks


def worker_pids(client) -> list[int]:
    return sorted(client.run(os.getpid).values())


@contextlib.contextmanager
def local_cluster(workers: int):
    """A local cluster of `workers` single-threaded worker processes on 127.0.0.1, started as `phd-cosim sweep
    --workers N` starts its own (cosim.sweep.local_cluster), and a client to it; at the end it is closed, any worker
    process still alive then is stopped by its PID, and so is the resource tracker process that starting the workers
    (multiprocessing's spawn) left (it would otherwise outlive this script briefly)."""
    from distributed import Client

    from cosim.sweep.local_cluster import local_cluster as product_cluster

    pids: list[int] = []
    try:
        with product_cluster(workers, dashboard=False) as cluster, Client(cluster) as client:
            pids = worker_pids(client)
            yield client, cluster, pids
    finally:
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        from multiprocessing import resource_tracker

        tracker = resource_tracker._resource_tracker
        if getattr(tracker, "_pid", None) is not None:
            tracker._stop()  # closes its pipe and waits for its PID


def idle_cpu_per_second(seconds: float = 3.0) -> float:
    """CPU seconds per second this process (client, scheduler, nannies) spends with the cluster idle: heartbeats
    and monitors, a cost per second rather than per run."""
    cpu, start = time.process_time(), time.perf_counter()
    time.sleep(seconds)
    return (time.process_time() - cpu) / (time.perf_counter() - start)


def estimate(runs: int, run_s: float, fixed_s: float, client_run_s: float, idle: float, workers: int = 16) -> dict:
    """Elapsed seconds expected on `workers` workers with a core each and the client (with the scheduler) on a
    core of its own: fixed_s (the plan, the final table: serial, the same for any number of workers) + the runs at
    the slower of the workers' rate (workers / run_s) and the client's ((1 - idle) / client_run_s: its busy time
    per run, its CPU for scheduling and collecting results plus its waits for each task's rows, one round trip per
    task in turn, which more workers do not share; tasks are sized by time, so their number does not grow with the
    workers), + one task's worth of imbalance at the end (MIN_TASK_SECONDS, the last tasks' size)."""
    from cosim.sweep.batching import MIN_TASK_SECONDS

    worker_rate = workers / run_s
    client_rate = (1.0 - idle) / max(client_run_s, 1e-12)
    rate = min(worker_rate, client_rate)
    return {"seconds": fixed_s + runs / rate + MIN_TASK_SECONDS, "worker_rate": worker_rate,
            "client_rate": client_rate, "bound": "workers" if worker_rate <= client_rate else "client"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="out/design_map", help="folder of the sweep's table and map.png")
    parser.add_argument("--fmus", choices=["native", "python", "auto"], default="auto",
                        help="the file's fmus (auto: the C twins when gcc builds them)")
    args = parser.parse_args()
    if args.runs < 8 or args.workers < 1:
        parser.error("--runs must be >= 8 and --workers >= 1")
    from cosim.sweep import engine, store
    from cosim.sweep.engine import run_sweep
    from cosim.sweep.store import read_results

    out = Path(args.out).absolute()
    spec = design_map_spec(args.runs, args.fmus)
    clock = ClientClock()
    with tempfile.TemporaryDirectory() as tmp, local_cluster(args.workers) as (client, cluster, pids):
        address = cluster.scheduler_address
        run_sweep(design_map_spec(8, args.fmus), Path(tmp) / "warm", scheduler=address, progress=False)
        task_s = scheduler_seconds_per_task(client)
        idle = idle_cpu_per_second()
        import distributed

        clock.wrap(engine, "make_plan", "plan")
        clock.wrap(distributed.Future, "result", "fetch")  # the client waits for tasks' rows: one by one,
        clock.wrap(distributed.Client, "gather", "fetch")  # or the finished ones together
        for name in ("add", "flush", "finish"):
            clock.wrap(store.ResultStore, name, name)
        cpu, start = time.process_time(), time.perf_counter()
        summary = run_sweep(spec, out, scheduler=address, progress=False)
        elapsed, client_cpu = time.perf_counter() - start, time.process_time() - cpu
        table = read_results(out)
        alive = worker_pids(client)
    busy = float(np.nansum(table["wall_time_s"]))
    runs = summary["runs"]
    run_s = busy / runs
    seconds = clock.seconds
    fixed = seconds.get("plan", 0.0) + seconds.get("finish", 0.0)
    tasks = math.ceil(runs / max(1, summary["batch_size"]))
    client_run_s = (max(0.0, client_cpu - fixed - idle * elapsed) + seconds.get("fetch", 0.0)) / runs
    model = estimate(runs, run_s, fixed, client_run_s, idle)
    path = draw(table, out / "map.png")
    grid = " x ".join(str(c) for c in grid_counts(args.runs))
    print(f"{runs} runs ({grid}: {', '.join(AXES)}), {summary['failed']} failed, {summary['fmus']}, "
          f"{summary['workers']} workers (PIDs {pids}; alive at the end {alive})")
    print(f"elapsed {elapsed:.1f} s, {runs / elapsed:.0f} runs/s; per core {1 / run_s:.0f} runs/s "
          f"(mean run {1e3 * run_s:.3f} ms); overhead {100 * (1 - busy / (summary['workers'] * elapsed)):.1f} % "
          f"[goal: under 60 s on 2 cores]")
    print(f"client: plan {seconds.get('plan', 0):.2f} s, store.add {seconds.get('add', 0):.2f} s (part files, "
          f"in add and the final table: {seconds.get('flush', 0):.2f} s), final table {seconds.get('finish', 0):.2f} "
          f"s; its CPU over the "
          f"sweep {client_cpu:.1f} s (client + scheduler, one process); {summary['batch_size']} runs per task "
          f"(median), about {tasks} tasks; waiting for the tasks' rows {seconds.get('fetch', 0):.2f} s; an empty task "
          f"through the scheduler {1e3 * task_s:.2f} ms; idle, this process takes {100 * idle:.1f} % of a core")
    print(f"16 workers (one core each, the client on its own): about {model['seconds']:.1f} s = fixed "
          f"{fixed:.1f} s + {runs} runs at min(workers: 16 / {1e3 * run_s:.3f} ms = {model['worker_rate']:.0f}/s, "
          f"client: (1 - {idle:.3f}) / {1e6 * client_run_s:.1f} us of its busy time per run = "
          f"{model['client_rate']:.0f}/s) + the last task ({model['bound']} bound)")
    print(f"map: {path}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
