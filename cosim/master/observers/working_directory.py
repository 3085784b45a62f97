"""An observer that puts the working directory back after macro steps in which an FMU's fmi2DoStep moved it
(cosim.platform.working_directory): after every step in the Python loop, after every chunk in the compiled one."""
from __future__ import annotations

from cosim.master.observers.base import StepObserver
from cosim.platform.working_directory import KeptDirectory


class WorkingDirectoryWatch(StepObserver):
    every = 1
    exact = False  # the compiled loop checks after each chunk, which no host code runs inside

    def __init__(self):
        self.kept = KeptDirectory()

    def observe(self, steps_done: int, t: float) -> None:
        self.kept.restore("fmi2DoStep")
