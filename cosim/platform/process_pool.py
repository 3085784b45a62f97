"""Independent jobs (scenarios, check runs) on worker processes, the one way this package runs them in parallel.

Workers are spawned (never forked: FMU binaries and threads do not survive a fork) with SIGINT and SIGTERM
blocked until their initializer has set their handlers (a terminal Ctrl-C reaches the whole process group, the
workers too), ignore SIGINT (the parent decides) and stop their run at the next step boundary on SIGTERM
(cosim.platform.interrupts). A signal received by the parent stops the workers and raises Interrupted; the first
job that raises stops the rest."""
from __future__ import annotations

import multiprocessing
import os
import signal
import time
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from typing import Callable, Sequence

from cosim.platform.interrupts import Interrupted, children_start_deaf, ignore_interrupts_in_worker, received

STOP_WAIT = 30.0  # seconds the workers get to stop their runs and leave after SIGTERM
POLL = 0.1        # seconds between looks at the jobs, the signals and the progress


def run_jobs(function: Callable, items: Sequence, workers: int, order: Sequence[int] | None = None,
             progress: Callable[[int], None] = lambda done: None) -> list:
    """[function(item) for item in items], in the order of `items`.

    workers <= 1: one after another in this process. Otherwise on `workers` spawned processes, submitted in
    `order` (indices into items; the longest first, so that the workers end together). progress(n) is told how
    many jobs are done as they finish. The first exception a job raises is raised here (by the lowest index) once
    the jobs already running have ended."""
    items = list(items)
    if workers <= 1:
        results = []
        for item in items:
            results.append(function(item))
            progress(len(results))
        return results
    order = list(order) if order is not None else list(range(len(items)))
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=ignore_interrupts_in_worker) as pool:
        with children_start_deaf():  # the workers are spawned by submit (and its manager thread)
            futures = {i: pool.submit(function, items[i]) for i in order}
        while wait(futures.values(), timeout=POLL, return_when=FIRST_EXCEPTION).not_done:
            progress(sum(f.done() for f in futures.values()))
            if received() is not None:
                _stop_workers(pool)
                raise Interrupted(received())
            if any(f.done() and f.exception() is not None for f in futures.values()):
                break
        progress(len(items))
        return [futures[i].result() for i in range(len(items))]


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and ask each worker (SIGTERM) to stop its run at the next step boundary; the
    workers then leave normally, removing their temporary folders. A worker still alive after STOP_WAIT seconds
    is killed: one can block for ever writing a result to the pool, which no longer reads once it shuts down
    (seen: paper hung after a SIGINT that came while a scenario was sending its result)."""
    pool.shutdown(wait=False, cancel_futures=True)
    children = multiprocessing.active_children()
    for child in children:
        try:
            os.kill(child.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + STOP_WAIT
    for child in children:
        child.join(timeout=max(0.0, deadline - time.monotonic()))
        if child.is_alive():
            child.kill()
            child.join()
    pool.shutdown(wait=True)
