"""Gauss-Seidel: components step one after another in dependency order; each sees the outputs of the components
that already stepped (at t + h) and of the others at t. A sampled-data controller placed before its plant thus
feeds the plant the torque computed from the plant's state at t, held over the step. When components form a
cycle whose variables do not (Coupling.settle), the inputs concerned are set again at t + h after the step, so
every output there holds its value for the inputs at t + h."""
from cosim.master.algorithms.base import Algorithm


class GaussSeidel(Algorithm):
    name = "gauss-seidel"

    def __init__(self, order: list[int] | None = None):
        self.order = order

    def step(self, coupling, n, t, h):
        order = self.order if self.order is not None else coupling.step_order
        due = coupling.due(n)
        pull, slaves, multiples = coupling.pull, coupling.slaves, coupling.multiples
        mark_stepped = coupling.mark_stepped
        everyone = len(due) == len(order)
        for i in order if everyone else [i for i in order if i in due]:
            pull(i)
            slaves[i].do_step(t, multiples[i] * h)
            mark_stepped(i)
        if everyone and coupling.settle and self.order is None:
            for i in coupling.settle:
                pull(i)
