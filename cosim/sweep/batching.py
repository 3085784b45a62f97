"""Runs grouped into tasks: contiguous ranges of the runs still to do, each long enough that the scheduler's
per-task cost (about 1-5 ms on dask) stays far under 5 % of the task's work, short enough that every worker
gets several tasks (load balance, progress). On dask the size is recomputed before every task from the runs
still to do and the measured seconds per run (guided scheduling: tasks shrink towards the end, so the workers
finish together)."""
from __future__ import annotations

import math

import numpy as np

TASK_SECONDS = 0.5  # work per task the size aims at
TASKS_PER_WORKER = 4  # at least this many tasks per worker when there are enough runs
MIN_TASK_SECONDS = 0.1  # the last, smallest tasks still carry this much work (dask's few ms per task < 5 %)
STEP_COST_S = 30e-6  # one macro step of a two-FMU pythonfmu loop, roughly, on this project's hardware
RUN_COST_S = 0.01  # instantiating and freeing the FMUs of one run, roughly


def estimated_run_seconds(steps: int, components: int) -> float:
    return RUN_COST_S + steps * STEP_COST_S * components / 2


def batch_size(runs: int, workers: int, run_seconds: float, fixed: int | None = None) -> int:
    """Runs per task: `fixed` if given, else enough for TASK_SECONDS of work, but no more than spreads the runs
    over TASKS_PER_WORKER tasks per worker, and no less than MIN_TASK_SECONDS of work."""
    if fixed:
        return fixed
    by_time = max(1, math.ceil(TASK_SECONDS / run_seconds))
    by_balance = max(1, math.ceil(runs / (TASKS_PER_WORKER * max(1, workers))))
    at_least = max(1, math.ceil(MIN_TASK_SECONDS / run_seconds))
    return max(1, min(by_time, max(by_balance, at_least)))


def batches(todo: np.ndarray, size):
    """(first, last + 1) ranges of at most `size` runs, covering the runs where todo is True, in run order.
    size: an int, or a function of the number of runs not yet handed out that gives the next range's size."""
    index = np.flatnonzero(todo)
    if len(index) == 0:
        return
    left = len(index)
    breaks = np.flatnonzero(np.diff(index) != 1) + 1
    for segment in np.split(index, breaks):
        start = 0
        while start < len(segment):
            count = max(1, int(size(left) if callable(size) else size))
            piece = segment[start:start + count]
            start += len(piece)
            left -= len(piece)
            yield int(piece[0]), int(piece[-1]) + 1


class MeasuredRunTime:
    """Seconds per run: the estimate until runs have finished, then the mean wall time of the finished ones."""

    def __init__(self, estimate: float):
        self.estimate, self.total, self.count = estimate, 0.0, 0

    def add(self, wall_times: np.ndarray) -> None:
        finite = wall_times[np.isfinite(wall_times)]
        self.total += float(finite.sum())
        self.count += len(finite)

    def __float__(self) -> float:
        return self.total / self.count if self.count else self.estimate
