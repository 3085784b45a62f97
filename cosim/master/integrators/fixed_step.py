"""The fixed-step driver of 'rk4' and 'euler': equal substeps between two stop times (contract 1: a span d takes
n = ceil(d / max_substep - 1e-9), at least 1, substeps of d / n), event indicators checked after every substep
and a sign change located by bisection of the substep to ROOT_TOLERANCE_S, completed_step() (the FMU told) after
every accepted substep."""
from __future__ import annotations

import math

import numpy as np

from cosim.master.integrators.euler import euler_step
from cosim.master.integrators.rk4 import rk4_step

ROOT_TOLERANCE_S = 1e-10  # a state event is placed at most this after the discrete solution's crossing [s]
STEPS = {"rk4": rk4_step, "euler": euler_step}


def substeps(span: float, max_substep: float | None) -> int:
    """How many equal substeps a span [s] takes (contract 1); one when max_substep is None."""
    if max_substep is None:
        return 1
    return max(1, int(math.ceil(span / max_substep - 1e-9)))


def crossed(before: np.ndarray, after: np.ndarray) -> bool:
    """Whether an event indicator changed domain (FMI 2.0: z > 0 against z <= 0)."""
    return bool(np.any((before > 0.0) != (after > 0.0)))


class FixedStepIntegrator:
    """Integrates `model` (an OdeModel, cosim.master.integrators) with `method` ('rk4' or 'euler') in substeps of
    at most max_substep [s] (None: one substep per span)."""

    def __init__(self, model, max_substep: float | None, method: str = "rk4"):
        self.model, self.max_substep, self.step = model, max_substep, STEPS[method]
        self.name = method

    def advance(self, t: float, t_stop: float) -> tuple[float, bool]:
        """From t to t_stop [s]: (t_stop, False), or (t, True) at a state or step event at t < t_stop (the model's
        states and time are set there; the caller handles the event)."""
        model, f = self.model, self.model.derivatives
        n = substeps(t_stop - t, self.max_substep)
        h = (t_stop - t) / n
        x, z = model.states(), model.indicators_now()
        for i in range(n):
            t0 = t + i * h
            t1 = t_stop if i == n - 1 else t + (i + 1) * h  # every substep is h long (contract 1)
            x_new = self.step(f, t0, x, h)
            z_new = model.indicators(t1, x_new) if model.nz else z
            if model.nz and crossed(z, z_new):
                return locate_crossing(model, lambda t, x, h: self.step(f, t, x, h), t0, x, z, h), True
            model.set_continuous(t1, x_new)
            if model.completed_step():
                return t1, True
            x, z = x_new, z_new
        return t_stop, False


def locate_crossing(model, step, t0: float, x: np.ndarray, z: np.ndarray, h: float) -> float:
    """The earliest step length in (0, h] after which an event indicator of `model` has crossed, to
    ROOT_TOLERANCE_S by bisection, with step(t0, x, length) -> the states after that length; the model is left at
    that time with those states. Returns the time [s]."""
    low, high = 0.0, h
    while high - low > ROOT_TOLERANCE_S:
        mid = 0.5 * (low + high)
        if mid <= low or mid >= high:
            break  # the float resolution of the interval
        if crossed(z, model.indicators(t0 + mid, step(t0, x, mid))):
            high = mid
        else:
            low = mid
    model.set_continuous(t0 + high, step(t0, x, high))
    return t0 + high
