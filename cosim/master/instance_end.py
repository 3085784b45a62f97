"""The end of a run's instances (terminate, then free or reset), bounded in time.

The end runs FMU code after the results exist, so it must not cost them: the front ends keep the rows (on disk)
before it begins (cosim.master.execution.simulate's `keep`), and here the instances end in a daemon thread the
caller waits for at most END_SECONDS: one long-lived worker per process, fed by a queue (starting and joining a
thread per run cost more than a short run's stepping). An instance whose end has not returned by then is left as it is (its thread
stays blocked in the FMU; later ends go to a new worker) and recorded in `stuck()`; the command line then says so in one line and exits
(cosim.cli.exit_policy), as no later call into that FMU could be trusted. A crash in the end (SIGSEGV) ends the
process, the rows already kept. This project's native twins (`ends_promptly`: straight-line C that returns) end in
the caller's thread when no other instance ends with them.
"""
from __future__ import annotations

import math
import os
import queue
import threading
from typing import Sequence

from cosim.errors import ConfigurationError
from cosim.platform.number_text import number_from_text

ENV = "PHD_COSIM_END_SECONDS"
END_SECONDS = 10.0  # [s] the wait for a run's instances to terminate and be freed (default)

_STUCK: list[str] = []  # "component 'x' did not return from <call> within 10 s", once each
_DEFERRED: list = []    # instances whose end waits for the next run's results to be kept (see defer)
MAX_DEFERRED = 16       # more are ended at once, oldest first (they live in memory meanwhile)


def defer(instance) -> None:
    """End `instance` later: with the next run's own instances, after that run's rows are kept, or at
    end_deferred() (the command line calls it when a command ends). A dry run's instances (the FMUs' checks of the
    start values before any run) end so: an FMU that crashes in its end then costs no results."""
    _DEFERRED.append(instance)
    if len(_DEFERRED) > MAX_DEFERRED:  # many dry runs (a sweep's presets) before any run: no rows exist yet
        end_instances([], keep_deferred=MAX_DEFERRED)


def deferred_count() -> int:
    """How many deferred instances wait for their end."""
    return len(_DEFERRED)


def end_deferred(seconds: float | None = None) -> list[str]:
    """End every deferred instance now, bounded as end_instances; returns what did not end in time."""
    return end_instances([], seconds)


def end_seconds() -> float:
    """The bound [s]: PHD_COSIM_END_SECONDS if set (a number > 0), else END_SECONDS; ConfigurationError naming
    the variable for anything else (checked before a run begins)."""
    text = os.environ.get(ENV)
    if text is None or not text.strip():
        return END_SECONDS
    try:
        value = number_from_text(text)  # the one reader of typed numbers: ASCII digits, no '_'
    except ValueError:
        value = math.nan
    if not (0 < value < math.inf):
        raise ConfigurationError(f"{ENV} = {text!r} is not allowed; it must be a number of seconds > 0")
    return value


def end_instances(instances: Sequence, seconds: float | None = None, keep_deferred: int = 0) -> list[str]:
    """free() each instance in turn (then the deferred ones but the newest `keep_deferred`) on the end worker thread,
    waited for at most `seconds` [s] (default end_seconds());
    returns the descriptions of the instances that did not end in time (also kept in stuck()). Exceptions of
    free() are not the caller's: the results are what counts."""
    cut = max(0, len(_DEFERRED) - keep_deferred)
    waiting = _DEFERRED[:cut]
    del _DEFERRED[:cut]
    pending = [i for i in [*instances, *waiting] if not getattr(i, "freed", False)]
    if not pending:
        return []
    if all(getattr(i, "ends_promptly", False) for i in pending):
        for instance in pending:  # this project's C twins: their end is straight-line C that returns, ended here
            try:                  # (handing them to the worker cost a thread switch, ~1 ms on a busy machine)
                instance.free()
            except Exception:  # noqa: BLE001 - as on the worker: the results are what counts
                pass
        return []
    if seconds is None:
        try:
            seconds = end_seconds()
        except ConfigurationError:  # reported by the run that checks it first; the end still needs a bound
            seconds = END_SECONDS
    worker = _worker()
    done = threading.Lock()
    done.acquire()  # released by the worker when every pending instance has ended
    worker.jobs.put((pending, done))
    if done.acquire(timeout=seconds):
        return []
    global _WORKER
    _WORKER = None  # this one stays blocked in the FMU: the next end gets a new worker
    instance = worker.current
    call = getattr(instance, "ending", "") or "its end"
    what = (f"component {getattr(instance, 'name', '?')!r} did not return from {call} within {seconds:g} s "
            f"({ENV} sets the wait)")
    _STUCK.append(what)
    return [what]


class _EndWorker:
    """A daemon thread that frees the instances of each job (pending, done) in turn and releases `done`;
    `current` is the instance whose free() runs (None between jobs)."""

    def __init__(self):
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()
        self.current = None
        self.pid = os.getpid()
        self.thread = threading.Thread(target=self._serve, name="phd-cosim-end", daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while True:
            pending, done = self.jobs.get()
            try:
                for instance in pending:
                    self.current = instance
                    try:
                        instance.free()
                    except BaseException:  # noqa: BLE001 - freeing the others (and serving later ends) matters more
                        pass
            finally:
                self.current = None
                done.release()


_WORKER: _EndWorker | None = None
_WORKER_LOCK = threading.Lock()


def _worker() -> _EndWorker:
    """This process's end worker, started on first use (again after one got stuck, or in a forked child, which
    inherits the object but not the thread)."""
    global _WORKER
    with _WORKER_LOCK:
        worker = _WORKER
        if worker is None or worker.pid != os.getpid() or not worker.thread.is_alive():
            worker = _WORKER = _EndWorker()
        return worker


def stuck() -> list[str]:
    """Every end that did not return in this process, oldest first."""
    return list(_STUCK)


__all__ = ["END_SECONDS", "ENV", "defer", "deferred_count", "end_deferred", "end_instances", "end_seconds",
           "stuck"]
