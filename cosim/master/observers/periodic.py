"""A user's function called every n macro steps (monitoring long runs)."""
from __future__ import annotations

from typing import Callable


class Observer:
    """Called as function(steps_done, t) after every `every`-th macro step (for monitoring long runs)."""

    def __init__(self, every: int, function: Callable[[int, float], None]):
        self.every, self.function = every, function
