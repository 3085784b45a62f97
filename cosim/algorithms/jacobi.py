"""Jacobi: the inputs of every due component are set from the outputs at t, then all due components step."""
from .base import Algorithm


class Jacobi(Algorithm):
    name = "jacobi"

    def step(self, coupling, n, t, h):
        due = coupling.due(n)
        for i in due:
            coupling.pull(i)
        for i in due:
            coupling.slaves[i].do_step(t, coupling.multiples[i] * h)
            coupling.mark_stepped(i)
