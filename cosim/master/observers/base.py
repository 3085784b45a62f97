"""The interface of an observer: what a run calls after its macro steps.

After macro step n (0-based; steps_done = n + 1, at t = grid(n + 1) [s]) the loop calls observe(steps_done, t) on
every observer whose `every` divides steps_done, in the order the observers were given (the recorder first, then
the progress bar, then the user's). An `exact` observer is called at exactly those steps in every loop (the
compiled loop ends its chunks there); one that is not exact (a progress display) may instead be called at any
step boundary, as often as the loop gets control (the compiled loop: after each chunk).
"""
from __future__ import annotations

from abc import ABC, abstractmethod


class StepObserver(ABC):
    every: int = 1      # macro steps between calls (>= 1)
    exact: bool = True  # called at exactly every `every`-th step (else: whenever the loop gets control)

    @abstractmethod
    def observe(self, steps_done: int, t: float) -> None:
        """Called after `steps_done` macro steps, the components at time t [s]."""
