"""'dopri5': the Dormand-Prince 5(4) embedded Runge-Kutta pair with local error control (rtol, atol as CVode's:
atol = rtol * each state's nominal unless given), the 5th-order solution propagated.

Why beside CVode: a co-simulation changes a model-exchange component's inputs at every communication point, and
each change is a jump in the right-hand side. CVode (BDF, a multistep method) must restart there at order 1 and
spends about its tolerance on every restart, so its error grows as (macro steps) x rtol: measured on ArmPlant in
the closed loop, 4.8e-5 rad after 5000 steps at rtol 1e-8. A one-step method has no history to lose: it takes
the macro step in one or a few steps of high order, whose error is far below the tolerance when the macro step
is short against the dynamics (measured: README "Model exchange").

Each span (advance) starts with a step of the whole span (at most max_step) and adapts from there, so a span's
result depends only on the model's state and inputs at its start: a restored state (a discard retry) continues
exactly as the first time. Events as the fixed-step driver: indicators checked after every accepted step, a sign
change located by bisection of that step to ROOT_TOLERANCE_S, completed_step() told after every accepted step."""
from __future__ import annotations

import math

import numpy as np

from cosim.master.integrators.failure import SolverFailure
from cosim.master.integrators.fixed_step import crossed, locate_crossing

MAX_STEPS = 100_000  # accepted or rejected steps per span at most; more: the solver failed
SAFETY, SHRINK_MOST, GROW_MOST = 0.9, 0.2, 5.0  # step-size control: h_new = h * clip(SAFETY * err^(-1/5))
SMALLEST = 16.0  # a step below SMALLEST ulps of t cannot make progress: the solver failed

# Dormand & Prince (1980), RK5(4)7M: nodes C, stage weights A, 5th-order weights B, error weights E = B - B*
C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
A = ((),
     (1 / 5,),
     (3 / 40, 9 / 40),
     (44 / 45, -56 / 15, 32 / 9),
     (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
     (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
     (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84))
B = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0)
E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)


def dopri_step(f, t: float, x: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(5th-order solution, its local error estimate) after one step of h [s] from (t, x); f(t, x) -> dx/dt."""
    k = [f(t, x)]
    for i in range(1, 7):
        stage = x.copy()
        for a, k_j in zip(A[i], k):
            if a:
                stage += (h * a) * k_j
        k.append(f(t + C[i] * h, stage))
    x_new = x.copy()
    error = np.zeros_like(x)
    for b, e, k_i in zip(B, E, k):
        if b:
            x_new += (h * b) * k_i
        if e:
            error += (h * e) * k_i
    return x_new, error


class Dopri5Integrator:
    """Integrates `model` (an OdeModel, cosim.master.integrators) with local error control: rtol relative, atol
    absolute tolerance (None: rtol * nominal), max_step [s] (None: the span)."""

    name = "dopri5"

    def __init__(self, model, rtol: float, atol: float | None, max_step: float | None):
        self.model, self.rtol, self.atol, self.max_step = model, rtol, atol, max_step
        self.steps = self.rejected = 0

    def _atol(self):
        """The absolute tolerance of each state (the nominals are read once per span: they change at events)."""
        if self.atol is not None or not self.model.nx:
            return self.atol if self.atol is not None else self.rtol
        return self.rtol * np.abs(self.model.nominals())

    def _step(self, t: float, x: np.ndarray, h: float) -> np.ndarray:
        return dopri_step(self.model.derivatives, t, x, h)[0]

    def advance(self, t: float, t_stop: float) -> tuple[float, bool]:
        """From t to t_stop [s]: (t_stop, False), or (t_event, True) at a state or step event before t_stop (the
        model's states and time are set there; the caller handles the event)."""
        model = self.model
        x, z, atol = model.states(), model.indicators_now(), self._atol()
        h = min(t_stop - t, self.max_step or math.inf)
        for _ in range(MAX_STEPS):
            last = t + h >= t_stop - 1e-9 * h  # the step ends the span: land on t_stop exactly
            if last:
                h = t_stop - t
            x_new, error = dopri_step(model.derivatives, t, x, h)
            scale = atol + self.rtol * np.maximum(np.abs(x), np.abs(x_new))
            ratio = math.sqrt(float(np.mean((error / scale) ** 2))) if len(x) else 0.0
            if not math.isfinite(ratio):
                ratio = math.inf
            grow = GROW_MOST if ratio == 0.0 else min(GROW_MOST, max(SHRINK_MOST, SAFETY * ratio ** -0.2))
            if ratio > 1.0:  # rejected: again, shorter
                self.rejected += 1
                h *= min(grow, 0.9)
                if h < SMALLEST * math.ulp(max(abs(t), 1.0)):
                    raise SolverFailure(f"dopri5 cannot meet rtol = {self.rtol!r} with a step above {h!r} s (the "
                                        f"error estimate is {ratio:.3g} x the tolerance)")
                continue
            self.steps += 1
            t_new = t_stop if last else t + h
            h_next = min(h * grow, self.max_step or math.inf)
            z_new = model.indicators(t_new, x_new) if model.nz else z
            if model.nz and crossed(z, z_new):
                return locate_crossing(model, self._step, t, x, z, t_new - t), True
            model.set_continuous(t_new, x_new)
            if model.completed_step():
                return t_new, True
            if last:
                return t_stop, False
            x, z, t = x_new, z_new, t_new
            h = min(h_next, t_stop - t)
        raise SolverFailure(f"dopri5 took more than {MAX_STEPS} steps between t = {t!r} s and {t_stop!r} s")
