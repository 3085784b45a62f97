"""The end of a run's instances (terminate, then free or reset), bounded in time.

The end runs FMU code after the results exist, so it must not cost them: the front ends keep the rows (on disk)
before it begins (cosim.master.execution.simulate's `keep`), and here the instances end in a daemon thread the
caller waits for at most END_SECONDS. An instance whose end has not returned by then is left as it is (its thread
stays blocked in the FMU) and recorded in `stuck()`; the command line then says so in one line and exits
(cosim.cli.exit_policy), as no later call into that FMU could be trusted. A crash in the end (SIGSEGV) ends the
process, the rows already kept.
"""
from __future__ import annotations

import math
import os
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
    """free() each instance in turn (then the deferred ones), in one daemon thread waited for at most `seconds` [s]
    (default end_seconds()), all but the newest `keep_deferred` deferred ones;
    returns the descriptions of the instances that did not end in time (also kept in stuck()). Exceptions of
    free() are not the caller's: the results are what counts."""
    cut = max(0, len(_DEFERRED) - keep_deferred)
    waiting = _DEFERRED[:cut]
    del _DEFERRED[:cut]
    pending = [i for i in [*instances, *waiting] if not getattr(i, "freed", False)]
    if not pending:
        return []
    if seconds is None:
        try:
            seconds = end_seconds()
        except ConfigurationError:  # reported by the run that checks it first; the end still needs a bound
            seconds = END_SECONDS
    bound = seconds
    current = [None]

    def end_all():
        for instance in pending:
            current[0] = instance
            try:
                instance.free()
            except Exception:  # noqa: BLE001 - freeing the others matters more
                pass
        current[0] = None

    worker = threading.Thread(target=end_all, name="phd-cosim-end", daemon=True)
    worker.start()
    worker.join(bound)
    if not worker.is_alive():
        return []
    instance = current[0]
    call = getattr(instance, "ending", "") or "its end"
    what = (f"component {getattr(instance, 'name', '?')!r} did not return from {call} within {bound:g} s "
            f"({ENV} sets the wait)")
    _STUCK.append(what)
    return [what]


def stuck() -> list[str]:
    """Every end that did not return in this process, oldest first."""
    return list(_STUCK)


__all__ = ["END_SECONDS", "ENV", "defer", "end_deferred", "end_instances", "end_seconds",
           "stuck"]
