"""The interface of a macro-step algorithm.

Call order per macro step n (time t = t0 + n*h [s]): execution calls `step(coupling, n, t, h)` once; the algorithm
sets the connected inputs (Coupling.pull) of every component that is due (Coupling.due: n is a multiple of its
step_multiple k) and calls its doStep(t, k*h) once, in its own order, marking it stepped (Coupling.mark_stepped).
On return every due component is at t + k*h; the others keep their outputs until they are due again.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

from cosim.master.coupling import Coupling


class Algorithm(ABC):
    name: str = ""

    @abstractmethod
    def step(self, coupling: Coupling, n: int, t: float, h: float) -> None:
        """Advance every due component from t [s] by its step_multiple * h [s]."""
