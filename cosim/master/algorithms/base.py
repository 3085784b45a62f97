"""The interface of a macro-step algorithm.

Call order per macro step n (time t = t0 + n*h [s]): execution calls `step(coupling, n, t, h)` once; the algorithm
sets the connected inputs (Coupling.pull, or gather then send) of every component that is due (Coupling.due: n is
a multiple of its step_multiple k) and calls its doStep(t, k*h) once, in its own order, marking it stepped
(Coupling.mark_stepped). On return every due component is at t + k*h; the others keep their outputs until they
are due again. `exchanges_after_step`: the algorithm sets the inputs after doStep, for t + h (execution then sets
the signals there too, after the step, so a row holds every input and output at its own time).
Before the first step, `initialize(coupling)` propagates the initial values and lets every component leave
initialization mode (cosim.master.initialization).
"""
from __future__ import annotations

from abc import ABC, abstractmethod

from cosim.master.coupling import Coupling
from cosim.master.initialization import leave_in_dependency_order


class Algorithm(ABC):
    name: str = ""
    exchanges_after_step: bool = False

    def initialize(self, coupling: Coupling) -> None:
        """Each component leaves initialization after the sources its initial outputs depend on."""
        leave_in_dependency_order(coupling)

    @abstractmethod
    def step(self, coupling: Coupling, n: int, t: float, h: float) -> None:
        """Advance every due component from t [s] by its step_multiple * h [s]."""
