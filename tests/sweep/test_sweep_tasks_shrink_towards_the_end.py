"""Sweep tasks: every run handed out once, in run order; sized from the runs not yet handed out (guided
scheduling), so the last tasks are small and the workers finish together, but never below MIN_TASK_SECONDS of
work; sized from measured run times once runs have finished."""
import math

import numpy as np

from cosim.sweep.batching import MIN_TASK_SECONDS, TASK_SECONDS, MeasuredRunTime, batch_size, batches


def test_every_run_to_do_is_in_exactly_one_task_in_run_order():
    todo = np.ones(1000, dtype=bool)
    todo[[0, 17, 18, 500, 999]] = False  # done already (--resume): tasks never span them
    ranges = list(batches(todo, lambda left: batch_size(left, 2, 0.001)))
    covered = np.concatenate([np.arange(a, b) for a, b in ranges])
    assert covered.tolist() == np.flatnonzero(todo).tolist()
    assert all(todo[a:b].all() for a, b in ranges)


def test_tasks_shrink_as_the_runs_left_shrink_down_to_the_minimum_work():
    run_s = 0.001  # 1 ms per run: 500 runs make TASK_SECONDS, 100 runs make MIN_TASK_SECONDS
    sizes = [b - a for a, b in batches(np.ones(20000, dtype=bool), lambda left: batch_size(left, 2, run_s))]
    assert sizes[0] == math.ceil(TASK_SECONDS / run_s)
    assert sizes == sorted(sizes, reverse=True)
    assert sizes[-2] == math.ceil(MIN_TASK_SECONDS / run_s)  # the last one holds what is left
    assert sum(sizes) == 20000
    # guided: while the balance bound rules, a task is 1 / (4 x workers) of what is left
    left = 20000 - sum(sizes[:-20])
    assert sizes[-20] == max(math.ceil(left / 8), math.ceil(MIN_TASK_SECONDS / run_s))


def test_a_fixed_size_is_kept():
    assert [b - a for a, b in batches(np.ones(10, dtype=bool), 4)] == [4, 4, 2]
    assert batch_size(10_000, 2, 0.001, fixed=7) == 7


def test_the_measured_run_time_replaces_the_estimate_once_runs_finished():
    per_run = MeasuredRunTime(0.04)
    assert float(per_run) == 0.04
    per_run.add(np.array([0.01, 0.03, np.nan]))  # a failed run has no wall time
    assert float(per_run) == 0.02
    assert batch_size(10_000, 2, float(per_run)) == math.ceil(TASK_SECONDS / 0.02)
