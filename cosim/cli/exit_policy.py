"""The command line's exit policy for commands that run FMU code: a signal or an Interrupted run is one line on
stderr and exit 130 (SIGINT) or 143 (SIGTERM); a hard stop removes the .part files this process is writing
(cosim.platform.tool_files keeps their list: never a glob by pid, which another PID namespace may share)."""
from __future__ import annotations

import signal
import sys
from typing import Callable

from cosim.platform.tool_files import remove_own_parts
from cosim.platform.interrupts import EXIT_CODES, Interrupted, on_hard_stop, received, stop_on_signals
from cosim.platform.text_forms import one_line

_registered = False


def run_interruptible(command: Callable, args, prefix: str) -> int:
    """Run a CLI command (function of the parsed args returning an exit code) with stop_on_signals: an
    Interrupted run, or a signal received at any time during the command, gives exit 130 (SIGINT) or 143
    (SIGTERM) with one line on stderr."""
    global _registered
    if not _registered:
        _registered = True
        on_hard_stop(remove_own_parts)  # the temporaries this process is writing, wherever they are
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
