"""The dask LocalCluster a sweep starts when it is given no scheduler: single-threaded worker processes on
127.0.0.1, logging nothing below CRITICAL, and without a dashboard neither of the two periodic jobs that only a
dashboard needs and that the runs measurably pay for.

Every run's error is in its row and a cluster that cannot run the sweep is one line, while a cluster closed with
runs in flight (Ctrl-C) has its workers log a traceback each for heartbeats the closing scheduler no longer answers:
hence CRITICAL. Without a dashboard no HTTP route is served (the scheduler and workers cannot run without an HTTP
server, so theirs listen on 127.0.0.1, on a free port, with no routes but distributed's own /sitemap.json, which
lists only itself); the workers' statistical profiler is off: it samples the running thread every 10 ms for the
dashboard's profile page, taking the GIL from the run in progress (2 workers: 4902 against 4665 runs/s, medians of 4
interleaved rounds of 20,000 runs); and the event loops measure their health every 200 ms instead of 20 ms (a figure
for the dashboard and for warnings this logging drops): an idle 2-worker cluster then takes 4.7-4.8 % of a core
instead of 7.9-8.9 % (its 3 processes over 10 s, measured twice)."""
from __future__ import annotations

import contextlib
import logging
import os
import signal
from typing import Iterator

from cosim.platform import interrupts

WITHOUT_DASHBOARD = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": [],
                     "distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "200ms"}
"""dask settings of a local cluster started without --dashboard (dask's defaults otherwise)."""


@contextlib.contextmanager
def local_cluster(workers: int | None, dashboard: bool) -> Iterator:
    """A LocalCluster of `workers` (default: the cores) worker processes; the dashboard on 127.0.0.1:8787 if
    `dashboard` (its pages need bokeh: without it `dashboard_note` says so). Closed, its processes stopped, on
    leaving the block, also when a signal held back while it started arrives as it ends."""
    import dask
    from distributed import LocalCluster

    with contextlib.ExitStack() as stack:
        stack.enter_context(dask.config.set({} if dashboard else WITHOUT_DASHBOARD))  # nannies pass it on
        # SIGINT blocked while the cluster starts its event-loop thread: every worker process its nannies spawn
        # from that thread (now or after a worker died) inherits the block, so a terminal Ctrl-C (sent to the
        # whole process group) never reaches a worker; this process alone decides, and closes the cluster.
        # SIGTERM is left alone: the nannies stop stuck workers with it. The cluster is on the stack before the
        # block ends: a SIGINT held back meanwhile arrives there, and the stack closes the cluster.
        with interrupts.children_start_deaf((signal.SIGINT,)):
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address="127.0.0.1:8787" if dashboard else "127.0.0.1:0",
                scheduler_kwargs={"dashboard": dashboard}, silence_logs=logging.CRITICAL))
        yield cluster


def dashboard_note() -> str | None:
    """What a user of --dashboard should know when bokeh, which draws its pages, is not installed (else None):
    distributed then serves only a page saying so."""
    import importlib.util

    if importlib.util.find_spec("bokeh") is not None:
        return None
    return "the dashboard's pages need bokeh >= 3.1.0, which is not installed here (pip install 'bokeh>=3.1.0')"
