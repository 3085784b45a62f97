"""The command line's exit policy for commands that run FMU code: a signal or an Interrupted run is one line on
stderr and exit 130 (SIGINT) or 143 (SIGTERM); a hard stop removes this process's .part files under --out."""
from __future__ import annotations

import os
import signal
import sys
from typing import Callable

from cosim.platform.interrupts import EXIT_CODES, Interrupted, on_hard_stop, received, stop_on_signals
from cosim.platform.text_forms import one_line


def _remove_own_parts(folder: str) -> None:
    """Remove the .part temporaries this process left in `folder` (cosim.platform.tool_files names them with its
    pid)."""
    import glob

    for path in glob.glob(os.path.join(glob.escape(folder), f".*.phd-cosim.{os.getpid()}.*.part")):
        try:
            os.remove(path)
        except OSError:
            pass


def run_interruptible(command: Callable, args, prefix: str) -> int:
    """Run a CLI command (function of the parsed args returning an exit code) with stop_on_signals: an
    Interrupted run, or a signal received at any time during the command, gives exit 130 (SIGINT) or 143
    (SIGTERM) with one line on stderr."""
    out = getattr(args, "out", None)
    if out and out != "-":
        folder = os.path.abspath(out if os.path.isdir(out) else os.path.dirname(out) or ".")
        on_hard_stop(lambda: _remove_own_parts(folder))
    with stop_on_signals():
        try:
            code = command(args)
        except Interrupted as stop:
            print(f"{prefix}: {one_line(stop)}", file=sys.stderr)
            return stop.exit_code
        signum = received()
        if signum is not None:
            print(f"{prefix}: interrupted by {signal.Signals(signum).name}", file=sys.stderr)
            return EXIT_CODES[signum]
        return code
