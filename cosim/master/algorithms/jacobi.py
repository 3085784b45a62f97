"""jacobi-exchange-before-step (also accepted as `jacobi`, its name until the exchange-after-step variant was
added): at the start of macro step n every connected output is read (at t_n) before any input is set, then the
inputs are set, then all due components step. Rows are recorded right after the steps, before the next exchange:
an output with direct feedthrough shows k*u of the input it stepped with, so a chain source -> gain -> gain records
y1[n] = k1*x[n-1], y2[n] = k1*k2*x[n-2] (n >= 2; the initial values are propagated down the chain, so
y1[0] = k1*x[0], y2[0] = y2[1] = k1*k2*x[0]); libcosim records the same rows. The inputs a step from t_n sees are
those of jacobi-exchange-after-step once initialized; what differs is the record and the initialization
(leave_in_dependency_order: a value computed on leaving initialization passes a feedthrough gain before the first
step, one step earlier than in ecos and libcosim)."""
from cosim.master.algorithms.base import Algorithm


class Jacobi(Algorithm):
    name = "jacobi-exchange-before-step"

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


JacobiExchangeBeforeStep = Jacobi
