"""The progress bar of a run (tqdm on stderr) as an observer: updated every 1024 macro steps by the Python loop,
after each chunk by the compiled loop."""
from __future__ import annotations

import sys

from cosim.master.observers.base import StepObserver


class ProgressBar(StepObserver):
    """A tqdm bar over n_steps macro steps that appears only after a second, only when stderr is a terminal, and
    only if `show`; use it as a context manager (the bar is closed at exit)."""

    every = 1024
    exact = False

    def __init__(self, n_steps: int, show: bool):
        self.bar = None  # no bar to show: tqdm (and the multiprocessing lock it makes) is not even imported
        if show and sys.stderr.isatty():
            from tqdm import tqdm  # only a run that may show it loads it

            self.bar = tqdm(total=n_steps, unit="step", delay=1.0, leave=False)
        self.done = 0  # steps the bar shows

    def observe(self, steps_done: int, t: float) -> None:
        if self.bar is not None:
            self.bar.update(steps_done - self.done)
        self.done = steps_done

    def __enter__(self) -> "ProgressBar":
        if self.bar is not None:
            self.bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)
