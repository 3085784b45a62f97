"""SIGINT and SIGTERM stop a run at the next macro-step boundary (or the next piece of a macro step split at an
event between grid points); a wall-clock limit does the same.

FMUs built with pythonfmu run in this interpreter, so a KeyboardInterrupt raised by Python's default handler
usually lands inside an FMU's code and comes back as fmi2Fatal. Here the handlers only set a flag (`StopFlag`)
that the step loop reads between macro steps (and their pieces); the run then raises `Interrupted` carrying the
rows so far. A second
SIGINT within HARD_STOP_WINDOW seconds (exit 130), or a second SIGTERM at any time (exit 143), stops the process at
once, even while an FMU is stuck in one doStep: a watcher thread reads the signals from the interpreter's wake-up pipe,
removes the registered temporary files and folders, kills child processes and exits. The watcher needs the GIL;
when one C call holds it (a pythonfmu FMU's long builtin call), the handlers are one-shot at the C level
(cosim.platform.one_shot_handlers, Linux/glibc): the first signal gives the signal its default action back, the
watcher arms the handler again when it runs, and a second signal the watcher cannot see ends the process by the
signal's default action (killed by SIGTERM / SIGINT; its temporary files are left to the next run's stale cleanup).
PHD_COSIM_ONE_SHOT_HANDLERS=0 turns that off (the handler stays Python's: a second signal then waits for the GIL).
"""
from __future__ import annotations

import os
import signal
import threading
import time
from contextlib import contextmanager
from typing import Callable, Iterator

from cosim.errors import PicklableError
from cosim.platform import one_shot_handlers

try:  # the handler as installed: signal.getsignal converts it to an enum member first (~3 us, once per run)
    from _signal import getsignal as _installed_handler
except ImportError:  # not CPython
    _installed_handler = signal.getsignal

EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}
HARD_STOP_WINDOW = 1.0  # [s] a second SIGINT within this time of the first stops at once


class Interrupted(PicklableError, KeyboardInterrupt):
    """The run was stopped by SIGINT or SIGTERM at a step boundary; `result` holds the rows recorded so far.
    A KeyboardInterrupt (not an Exception), so code that handles failed runs lets it through."""

    def __init__(self, signum: int, result=None, time: float | None = None):
        super().__init__(signum, result, time)
        self.signum, self.result, self.time = signum, result, time
        self.note = ""  # what a front end adds to the one line (e.g. where the rows so far were written)

    @property
    def exit_code(self) -> int:
        return EXIT_CODES.get(self.signum, 128 + int(self.signum))

    def __str__(self) -> str:
        name = signal.Signals(self.signum).name
        return (f"interrupted by {name}" + (f" at t = {self.time!r} s" if self.time is not None else "")
                + (f"; {self.note}" if self.note else ""))


class StopFlag:
    """Read by the step loop before each macro step and each piece of a split one: `stop` turns true when a signal
    arrives or the run's wall-clock limit passes; `signum` / `reason` say which."""

    __slots__ = ("stop", "signum", "reason", "mirror")

    def __init__(self):
        self.stop, self.signum, self.reason = False, None, ""
        self.mirror = None  # an array whose [0] turns 1 with `stop` (the compiled loop reads it every step)

    def request(self, signum: int | None = None, reason: str = "") -> None:
        if not self.stop:
            self.signum, self.reason = signum, reason
            self.stop = True
            if self.mirror is not None:
                self.mirror[0] = 1


_ACTIVE: set[StopFlag] = set()  # the runs in progress
_RECEIVED: list[int] = []       # signals received while our handlers were installed (sticky)
_CLEANUP: list[Callable[[], None]] = []  # run by a hard stop before the process exits


def received() -> int | None:
    """The first SIGINT or SIGTERM received since the handlers were installed, or None."""
    return _RECEIVED[0] if _RECEIVED else None


def _handler(signum, _frame) -> None:
    _RECEIVED.append(signum)
    for flag in list(_ACTIVE):
        flag.request(signum)


def hold_signals() -> None:
    """Record SIGINT and SIGTERM as flags from now on (a program's first line; stop_on_signals takes over)."""
    for s in EXIT_CODES:
        signal.signal(s, _handler)


def release_signals() -> int | None:
    """Give SIGINT and SIGTERM back their default behaviour; returns the exit code of a signal already held."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    return EXIT_CODES[_RECEIVED[0]] if _RECEIVED else None


def on_hard_stop(function: Callable[[], None]) -> None:
    """Call `function` (remove a temporary folder, ...) if the process is stopped at once by a second SIGINT."""
    _CLEANUP.append(function)


def remove_on_hard_stop(path) -> Callable[[], None]:
    """Register removal of a file or folder for a hard stop; returns the registered function (for forget())."""
    def remove(path=os.fspath(path)):
        if os.path.isdir(path):
            from cosim.platform.tool_files import remove_temporary_folder

            remove_temporary_folder(path)  # with the lock file beside it, when it is one of tool_files' folders
        elif os.path.lexists(path):
            os.remove(path)
    on_hard_stop(remove)
    return remove


def forget(function: Callable[[], None]) -> None:
    if function in _CLEANUP:
        _CLEANUP.remove(function)


_TERMS = [0]  # SIGTERMs the watchers read while an outermost stop_on_signals is active
_WORKER = [False]  # a worker process of this package: its parent stops it (SIGTERM, then SIGKILL), no hard stop
_DEPTH = [0]  # stop_on_signals contexts active (nested: a sweep's inside its command's)
_ONE_SHOT: dict[int, object] = {}  # signum -> the one-shot sigaction to arm again (while a watcher is active)
_HARD_STOPPING = threading.Event()  # set once a hard stop began: the main thread must not finish first


def _hard_stop(code: int) -> None:
    import multiprocessing

    _HARD_STOPPING.set()
    for function in list(_CLEANUP):
        try:
            function()
        except Exception:  # noqa: BLE001 - clean up as much as possible, then exit
            pass
    for child in multiprocessing.active_children():
        child.kill()
    try:
        name = b"SIGTERM" if code == EXIT_CODES[signal.SIGTERM] else b"SIGINT"
        os.write(2, b"phd-cosim: interrupted twice (" + name + b"): stopped at once\n")
    finally:
        os._exit(code)


def _watch(read_fd: int) -> None:
    """Counts SIGINTs and SIGTERMs from the wake-up pipe (written by the C-level handler even while Python code
    cannot run): a second SIGINT within HARD_STOP_WINDOW, or a second SIGTERM at any time (a supervisor asking
    again), stops the process at once with the second signal's exit code."""
    last_int = None
    while True:
        try:
            data = os.read(read_fd, 64)
        except OSError:
            return
        if not data:
            return
        for signum in data:
            _arm_again(signum)  # the first signal reset it to its default action: Python's handler again
            if signum == signal.SIGTERM and not _WORKER[0]:
                _TERMS[0] += 1  # counted across nested stop_on_signals (a sweep's inside its command's)
                if _TERMS[0] >= 2:
                    _hard_stop(EXIT_CODES[signal.SIGTERM])
            elif signum == signal.SIGINT:
                now = time.monotonic()
                if last_int is not None and now - last_int <= HARD_STOP_WINDOW:
                    _hard_stop(EXIT_CODES[signal.SIGINT])
                last_int = now


def _one_shot_wanted() -> bool:
    return (one_shot_handlers.SUPPORTED and not _WORKER[0]
            and os.environ.get("PHD_COSIM_ONE_SHOT_HANDLERS", "1") != "0")


def _make_one_shot() -> None:
    """SIGINT and SIGTERM handlers one-shot at the C level, remembered for the watcher to arm again."""
    for s in EXIT_CODES:
        if one_shot_handlers.make_one_shot(s):
            _ONE_SHOT[s] = one_shot_handlers.snapshot(s)


def _arm_again(signum: int) -> None:
    action = _ONE_SHOT.get(signum)
    if action is not None:
        one_shot_handlers.install_again(signum, action)


def keep_one_shot(signum: int) -> None:
    """After `signum`'s handler was installed again (cosim.platform.signal_guard.rearm): one-shot again while a
    hard-stop watcher is active in this process."""
    if signum in _ONE_SHOT and signal.getsignal(signum) is _handler and _one_shot_wanted():
        one_shot_handlers.make_one_shot(signum)


@contextmanager
def stop_on_signals(hard_stop: bool = True) -> Iterator[None]:
    """While active (main thread only), SIGINT and SIGTERM set every running simulation's StopFlag instead of
    raising; with hard_stop, a second SIGINT within HARD_STOP_WINDOW exits at once. In a worker process of this
    package (ignore_interrupts_in_worker) only SIGTERM is taken: SIGINT stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    # a worker process keeps ignoring SIGINT (its parent decides, and stops it with SIGTERM): a sweep run inside a
    # process pool's worker took the terminal's Ctrl-C as its own and ended before the parent had decided
    taken = (signal.SIGTERM,) if _WORKER[0] else tuple(EXIT_CODES)
    previous = {s: signal.signal(s, _handler) for s in taken}
    _DEPTH[0] += 1
    pipe = None
    if hard_stop:
        pipe = os.pipe()
        os.set_blocking(pipe[1], False)
        old_fd = signal.set_wakeup_fd(pipe[1], warn_on_full_buffer=False)
        threading.Thread(target=_watch, args=(pipe[0],), name="phd-cosim-hard-stop", daemon=True).start()
        if _one_shot_wanted():
            _make_one_shot()
    try:
        yield
    finally:
        if _HARD_STOPPING.is_set():  # the watcher is removing files under our feet and will exit the process
            time.sleep(60)
        for s, handler in previous.items():
            signal.signal(s, handler)  # without SA_RESETHAND
        _DEPTH[0] -= 1
        if not _DEPTH[0]:
            _TERMS[0] = 0
        if _DEPTH[0] and _ONE_SHOT and _one_shot_wanted():  # an outer context's watcher is still active
            _make_one_shot()
        elif not _DEPTH[0]:
            _ONE_SHOT.clear()
        if pipe:
            signal.set_wakeup_fd(old_fd)
            os.close(pipe[1])  # the watcher reads end-of-file and ends


BLOCKED_IN_CHILDREN = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def children_start_deaf(signals=BLOCKED_IN_CHILDREN) -> Iterator[None]:
    """Block `signals` in the calling thread while worker processes (and the threads that will start more of them)
    are started: a blocked signal mask is inherited through fork and exec, so a terminal Ctrl-C (SIGINT to the
    whole foreground process group) cannot reach a child before it installs its own handlers, nor print a
    KeyboardInterrupt traceback from its imports. Signals sent meanwhile stay pending and reach this thread's
    handlers when the block ends. The multiprocessing resource tracker starts its own child the same way, but then
    unblocks SIGINT and SIGTERM in the calling thread whatever the mask was (CPython 3.11): it is started here
    first, so that no queue or lock made inside the block starts it and lifts the block."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def ignore_interrupts_in_worker() -> None:
    """Initializer of worker processes (started under children_start_deaf): SIGINT is ignored (the parent
    decides), SIGTERM stops the current run at its next step boundary (the parent sends it to stop the workers),
    and the wake-up pipe inherited through fork is let go (else the parent's watcher would count the workers'
    SIGTERMs as its own second one); then both are unblocked."""
    _WORKER[0] = True  # a second SIGTERM is the parent's business (seen once: a worker's own "interrupted twice" line)
    _ONE_SHOT.clear()  # inherited through fork: a worker's handlers stay Python's (signal.signal: no SA_RESETHAND)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _handler)
    if threading.current_thread() is threading.main_thread():
        signal.set_wakeup_fd(-1)  # a forked worker inherits the parent's wake-up pipe: its SIGTERM is not the parent's
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, BLOCKED_IN_CHILDREN)


@contextmanager
def run_flag(timeout: float | None = None, stepping: Callable[[], str] | None = None) -> Iterator[StopFlag]:
    """A StopFlag for one run: set by SIGINT/SIGTERM (also one received before the run began), and after
    `timeout` seconds [s] of wall-clock time, with the reason naming what `stepping()` says was running."""
    flag = StopFlag()
    if _RECEIVED:
        flag.request(_RECEIVED[0])
    own_handler = None
    if (threading.current_thread() is threading.main_thread()
            and _installed_handler(signal.SIGINT) is signal.default_int_handler):
        own_handler = signal.signal(signal.SIGINT, _handler)  # library use: Ctrl-C stops at a step boundary too
    timer = None
    if timeout is not None:
        def expire():
            flag.request(reason=f"the run exceeded its wall-clock limit of {timeout:g} s"
                                + (f" while {stepping()}" if stepping else ""))
        timer = threading.Timer(timeout, expire)
        timer.daemon = True
        timer.start()
    _ACTIVE.add(flag)
    try:
        yield flag
    finally:
        _ACTIVE.discard(flag)
        if timer:
            timer.cancel()
        if own_handler is not None:
            signal.signal(signal.SIGINT, own_handler)
            if _RECEIVED and not _installed_by_cli():
                _RECEIVED.clear()


def _installed_by_cli() -> bool:
    return signal.getsignal(signal.SIGTERM) is _handler


__all__ = ["BLOCKED_IN_CHILDREN", "EXIT_CODES", "HARD_STOP_WINDOW", "Interrupted", "StopFlag", "children_start_deaf",
           "forget", "hold_signals", "ignore_interrupts_in_worker", "release_signals", "on_hard_stop", "received",
           "remove_on_hard_stop", "run_flag", "stop_on_signals"]
