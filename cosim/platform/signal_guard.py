"""The tool's SIGINT and SIGTERM handlers, armed again after FMU code that may have replaced them.

An FMU can call C's signal(SIGINT, SIG_IGN) (in a library constructor, fmi2Instantiate, ...), which Ctrl-C then no
longer reaches, while Python's own table still names the tool's handler (signal.getsignal cannot see the change).
`rearm()` installs again, at the C level, what Python's table holds, after the calls that set an FMU up and tear it
down, and every few thousand macro steps (cosim.master.observers.host_state). While a hard-stop watcher is active,
the handlers stay one-shot at the C level (SA_RESETHAND, cosim.platform.one_shot_handlers). Where sigaction can be
read (one_shot_handlers.SUPPORTED), a disposition unchanged since the last rearm costs one read per signal (~1 us)
and nothing is installed: about 20 rearms per run made a quarter of a short sweep run's time otherwise.
"""
from __future__ import annotations

import signal
import threading

from cosim.platform import interrupts, one_shot_handlers

GUARDED = (signal.SIGINT, signal.SIGTERM)


def rearm() -> None:
    """Install again, for SIGINT and SIGTERM, the handler Python's table holds (main thread only; elsewhere Python
    cannot set handlers, and the main thread's next rearm does it)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for signum in GUARDED:
        now = _disposition(signum)
        if now is not None and _ARMED.get(signum) == now:
            continue  # as this function left it: no FMU (and no Python code) changed it since
        handler = signal.getsignal(signum)
        if handler is not None:  # None: installed outside Python; nothing of ours to put back
            signal.signal(signum, handler)
            interrupts.keep_one_shot(signum)  # signal.signal drops SA_RESETHAND (cosim.platform.one_shot_handlers)
        _ARMED[signum] = _disposition(signum)


_ARMED: dict[int, tuple | None] = {}  # signum -> (handler address, flags) as rearm() left it


def _disposition(signum: int) -> tuple | None:
    """(handler address, flags) installed at the C level now; None where sigaction cannot be read."""
    action = one_shot_handlers.snapshot(signum)
    return None if action is None else (action.handler, action.flags)
