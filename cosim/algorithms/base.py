"""The interface of a macro-step algorithm.

Call order per macro step n (time t = t0 + n*h [s]): execution calls `step(coupling, t, h)` once; the algorithm
sets every connected input (Coupling.pull) and calls every component's doStep(t, h) exactly once, in its own order,
marking each stepped component (Coupling.mark_stepped). On return all components are at t + h.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

from ..coupling import Coupling


class Algorithm(ABC):
    name: str = ""

    @abstractmethod
    def step(self, coupling: Coupling, t: float, h: float) -> None:
        """Advance every component from t to t + h [s]."""
