"""Jacobi: every component's inputs are set from the outputs at t, then all components step."""
from .base import Algorithm


class Jacobi(Algorithm):
    name = "jacobi"

    def step(self, coupling, t, h):
        n = len(coupling.slaves)
        for i in range(n):
            coupling.pull(i)
        for i in range(n):
            coupling.slaves[i].do_step(t, h)
            coupling.mark_stepped(i)
