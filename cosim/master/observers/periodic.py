"""A user's function called every n macro steps (monitoring long runs)."""
from __future__ import annotations

from typing import Callable

from cosim.master.observers.base import StepObserver


class Observer(StepObserver):
    """Called as function(steps_done, t) after every `every`-th macro step (for monitoring long runs)."""

    def __init__(self, every: int, function: Callable[[int, float], None]):
        self.every, self.function = every, function

    def observe(self, steps_done: int, t: float) -> None:
        self.function(steps_done, t)
