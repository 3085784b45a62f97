"""Runs grouped into tasks: contiguous ranges of the runs still to do, each long enough that the scheduler's
per-task cost (about 1-5 ms on dask) stays far under 5 % of the task's work, short enough that every worker
gets several tasks (load balance, progress)."""
from __future__ import annotations

import math

import numpy as np

TASK_SECONDS = 0.5  # work per task the size aims at
TASKS_PER_WORKER = 4  # at least this many tasks per worker when there are enough runs
STEP_COST_S = 30e-6  # one macro step of a two-FMU pythonfmu loop, roughly, on this project's hardware
RUN_COST_S = 0.01  # instantiating and freeing the FMUs of one run, roughly


def estimated_run_seconds(steps: int, components: int) -> float:
    return RUN_COST_S + steps * STEP_COST_S * components / 2


def batch_size(runs: int, workers: int, run_seconds: float, fixed: int | None = None) -> int:
    """Runs per task: `fixed` if given, else enough for TASK_SECONDS of work, but no more than spreads the runs
    over TASKS_PER_WORKER tasks per worker."""
    if fixed:
        return fixed
    by_time = max(1, math.ceil(TASK_SECONDS / run_seconds))
    by_balance = max(1, math.ceil(runs / (TASKS_PER_WORKER * max(1, workers))))
    return max(1, min(by_time, by_balance))


def batches(todo: np.ndarray, size: int):
    """(first, last + 1) ranges of at most `size` runs, covering the runs where todo is True, in run order."""
    index = np.flatnonzero(todo)
    if len(index) == 0:
        return
    breaks = np.flatnonzero(np.diff(index) != 1) + 1
    for segment in np.split(index, breaks):
        for start in range(0, len(segment), size):
            piece = segment[start:start + size]
            yield int(piece[0]), int(piece[-1]) + 1
