"""Cost of a sweep run's metrics and expressions on a real record: one 1 s T.4 run of `bench_sweep.py` (PHD, native
FMUs, 1 ms step: 1001 rows), its record taken as the sweep's worker hands it to compute_metrics, then timed.

    python benchmarks/bench_metrics.py [--rounds 7] [--number 2000]

Prints microseconds per run (median and range over the rounds; wall time and this process's CPU time, which a
loaded machine inflates less) for bench_sweep's metrics (stable, overshoot_pct, max_abs_torque, energy_J), for
every metric of METRICS, in numpy's form and in the compiled one pass (cosim/sweep/metrics_kernel.py, used where
numba is loaded, as in sweeps), and for an expression evaluated the way a run does (parsed once per process).
Goal: bench_sweep's metrics <= 50 us per run.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


def one_record():
    """(record, metrics, observe, target, step time, settle) of one bench_sweep run, as the worker gives them."""
    import bench_sweep

    import cosim.sweep.runner as runner
    from cosim.fmus.choose import loop_fmus
    from cosim.sweep.engine import run_sweep

    taken = []
    measure = runner.compute_metrics

    def keep(record, *rest):
        taken.append((record.copy(), *rest))
        return measure(record, *rest)

    runner.compute_metrics = keep
    try:
        with tempfile.TemporaryDirectory() as tmp:
            data = bench_sweep.spec(2, 1.0, "native")
            run_sweep(data, Path(tmp) / "out", serial=True, progress=False,
                      fmus=loop_fmus("native", Path(tmp) / "fmu"))
    finally:
        runner.compute_metrics = measure
    return taken[0]


def per_call(function, rounds: int, number: int) -> tuple[list[float], list[float]]:
    """([wall us per call], [CPU us per call]) for each round."""
    wall, cpu = [], []
    for _ in range(rounds):
        w, c = time.perf_counter(), time.process_time()
        for _ in range(number):
            function()
        wall.append((time.perf_counter() - w) / number * 1e6)
        cpu.append((time.process_time() - c) / number * 1e6)
    return wall, cpu


def spread(values: list[float]) -> str:
    return f"{statistics.median(values):.1f} ({min(values):.1f}-{max(values):.1f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--number", type=int, default=2000, help="calls per round")
    args = parser.parse_args()
    import numba  # noqa: F401 - loaded as in a sweep, so the compiled form is available

    import cosim.sweep.metrics as metrics
    from cosim.sweep.expressions import evaluate, parse_expression

    record, names, observe, target, step_time, settle = one_record()
    print(f"record: {len(record)} rows, {len(record.dtype.names)} columns; metrics of bench_sweep: {list(names)}\n")
    print("| what | wall [us per run] | CPU [us per run] |", "|---|---|---|", sep="\n")
    for form in ("numpy", "compiled"):
        metrics.use_kernel = form == "compiled"
        for label, chosen in (("bench_sweep's metrics", list(names)), ("every metric", list(metrics.METRICS))):
            wall, cpu = per_call(lambda: metrics.compute_metrics(record, chosen, observe, target, step_time, settle),
                                 args.rounds, args.number)
            print(f"| {label}, {form} | {spread(wall)} | {spread(cpu)} |")
    metrics.use_kernel = None
    text = "max(abs(plant.tau_act * plant.qd))"
    wall, cpu = per_call(lambda: evaluate(parse_expression(text), record), args.rounds, args.number)
    print(f"| expression `{text}` | {spread(wall)} | {spread(cpu)} |")
    print(f"\nmedian over {args.rounds} rounds of {args.number} calls (range); goal: bench_sweep's metrics <= 50 us")


if __name__ == "__main__":
    main()
