"""An observer that undoes what FMU code did to the host process while the components stepped: the working directory put back
after every macro step in the Python loop, after every chunk in the compiled one (cosim.platform.working_directory),
and the tool's SIGINT/SIGTERM handlers armed again every SIGNAL_EVERY steps or chunk (cosim.platform.signal_guard)."""
from __future__ import annotations

from cosim.master.observers.base import StepObserver
from cosim.platform import signal_guard
from cosim.platform.working_directory import KeptDirectory

SIGNAL_EVERY = 1024  # macro steps between re-arming the signal handlers (~1 us each time)


class HostStateWatch(StepObserver):
    every = 1
    exact = False  # the compiled loop calls it after each chunk; no host code runs inside a chunk

    def __init__(self):
        self.kept = KeptDirectory()
        self.armed_at = 0

    def observe(self, steps_done: int, t: float) -> None:
        self.kept.restore("a component's step")
        if steps_done - self.armed_at >= SIGNAL_EVERY:
            self.armed_at = steps_done
            signal_guard.rearm()
