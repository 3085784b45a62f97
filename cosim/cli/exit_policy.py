"""The command line's exit policy for commands that run FMU code: a signal or an Interrupted run is one line on
stderr and exit 130 (SIGINT) or 143 (SIGTERM); a hard stop removes the .part files this process is writing
(cosim.platform.tool_files keeps their list: never a glob by pid, which another PID namespace may share)."""
from __future__ import annotations

import os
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


def end_if_stuck(prefix: str, code: int, as_program: bool) -> int:
    """After a command: the deferred instances end (bounded); if an FMU never returned from its end (fmi2Terminate,
    fmi2FreeInstance; see cosim.master.instance_end, the results were kept before it), one line on stderr and exit 1 at
    once, as a program (os._exit after the exit functions: the thread blocked in the FMU would keep the interpreter from
    finishing, and nothing may call into that FMU again); in-process (tests, argv given) the line and 1."""
    from cosim.master.instance_end import end_deferred, stuck

    end_deferred()  # a dry run's instances no run ended (export-ssp, a sweep on dask): the outputs are written
    ends = stuck()
    if not ends:
        return code
    more = f" (and {len(ends) - 1} more)" if len(ends) > 1 else ""
    print(f"{prefix}: {ends[0]}{more}; the results are kept; exiting without waiting for it", file=sys.stderr)
    if not as_program:
        return code or 1
    import atexit

    sys.stdout.flush()
    sys.stderr.flush()
    atexit._run_exitfuncs()  # temporary folders; pythonfmu's exit-time release defused
    os._exit(code or 1)
