"""jacobi-exchange-after-step, the fixed-step algorithm of ecos (equal to it bit for bit) and OSP libcosim (which
feeds the FMUs the same values, but shows an output read right after doStep, before the exchange): all
due components step from t_n with the inputs they hold; then every connected output is read (at t_{n+1}) before
any input is set, and every input is set; signals are set for t_{n+1} after that. Rows are recorded after the
exchange, so an output with direct feedthrough shows the input it will step with: a chain source -> gain -> gain
records y1[n] = k1*x[n], y2[n] = k1*k2*x[n-1] (n >= 1; y2[0] = k1*k2*x[0]): one step of lag per hop after the
first, as every exchange reads the gain's output before its own input changes.

Before the first step the initial values are propagated with every component in initialization mode, all leave
it, and the inputs are exchanged once (cosim.master.initialization.leave_together), as ecos and libcosim do: an
output computed on leaving initialization (a controller's first torque) reaches the first component downstream
before the first step, and the next hop one step later."""
from cosim.master.algorithms.base import Algorithm
from cosim.master.initialization import leave_together


class JacobiExchangeAfterStep(Algorithm):
    name = "jacobi-exchange-after-step"
    exchanges_after_step = True

    def initialize(self, coupling):
        leave_together(coupling)
        self.exchange(coupling)

    def step(self, coupling, n, t, h):
        slaves, multiples, mark_stepped = coupling.slaves, coupling.multiples, coupling.mark_stepped
        for i in coupling.due(n):
            slaves[i].do_step(t, multiples[i] * h)
            mark_stepped(i)
        self.exchange(coupling)

    @staticmethod
    def exchange(coupling):
        """Every connected input from its source's output now, all outputs read before any input is set."""
        everyone = range(len(coupling.slaves))
        for i in everyone:
            coupling.gather(i)
        for i in everyone:
            coupling.send(i)
