"""Jacobi: every connected output is read at t before any input is set, then all due components step. Each
connection thus carries the value of the previous communication point (one step of lag per hop, also through
direct feedthrough), whatever order the components are declared in."""
from cosim.master.algorithms.base import Algorithm


class Jacobi(Algorithm):
    name = "jacobi"

    def step(self, coupling, n, t, h):
        due = coupling.due(n)
        gather, send, slaves, multiples = coupling.gather, coupling.send, coupling.slaves, coupling.multiples
        for i in due:
            gather(i)
        for i in due:
            send(i)
        for i in due:
            slaves[i].do_step(t, multiples[i] * h)
            coupling.mark_stepped(i)
