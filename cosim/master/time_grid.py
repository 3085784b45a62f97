"""The communication points t_n = start + n*step [s], computed exactly and rounded once.

`start + n*step` in floating point drifts (3*0.1 = 0.30000000000000004). Here start and step are taken as the
decimals the user wrote (the shortest text that reads back as the same float, `repr`), t_n is computed in integer
ticks of their common denominator and divided once, so each t_n is the float nearest to the exact decimal value:
a 0.1 s step gives 0.3, and the CSV shows 0.3.
"""
from __future__ import annotations

import math
from fractions import Fraction
from math import lcm

import numpy as np

from cosim.errors import PicklableError

MAX_STEPS = 10_000_000  # macro steps of one run: every recorded row is held in memory (and 1e300 s never ends)


class TooManySteps(PicklableError, ValueError):
    """A run of more than MAX_STEPS macro steps; `steps` (a float, possibly huge) says how many were asked."""

    def __init__(self, message: str, steps: float):
        super().__init__(message)
        self.steps = steps


def bounded_steps(start: float, stop: float, step: float, what: str = "") -> float:
    """(stop - start) / step [s / s], refused with TooManySteps above MAX_STEPS (what: who asks, put in front of the
    message, e.g. "--stop-time 1e300"). The single place the project's step bound lives: every run (command line,
    API, sweeps, checks, scenarios) computes its step count here."""
    ratio = (stop - start) / step
    if not ratio <= MAX_STEPS:  # also inf and nan
        count = f"{ratio:.10g}" if math.isfinite(ratio) else "too many to count"
        raise TooManySteps(f"{what + ': ' if what else ''}(stop_time - start_time) / step = ({stop!r} - {start!r}) s "
                           f"/ {step!r} s is {count} macro steps; at most {MAX_STEPS} ({MAX_STEPS:.0e}) per run "
                           "(the step is too small for the run, or the run too long)",
                           ratio)
    return ratio


def exact(value: float | str) -> Fraction:
    """The decimal a float was written as (its shortest round-trip text), or the text itself, as a fraction."""
    return Fraction(value if isinstance(value, str) else repr(float(value)))


class TimeGrid:
    """t(n) = start + n*step, exactly, as the nearest float; start and step [s] as floats or decimal text."""

    def __init__(self, start: float | str, step: float | str):
        s, h = exact(start), exact(step)
        if h <= 0:
            raise ValueError(f"step = {step!r} is not allowed; it must be > 0")
        self.denominator = lcm(s.denominator, h.denominator)
        self.start_ticks = s.numerator * (self.denominator // s.denominator)
        self.step_ticks = h.numerator * (self.denominator // h.denominator)

    def __call__(self, n: int) -> float:
        """t_n [s]; int / int is correctly rounded in Python, so this is the float nearest to the exact value."""
        return (self.start_ticks + n * self.step_ticks) / self.denominator

    def times(self, n_first: int, n_last: int, every: int = 1) -> np.ndarray:
        """t_n for n = n_first, n_first + every, ... n_last (inclusive), as float64 [s]."""
        return np.array([self(n) for n in range(n_first, n_last + 1, every)], dtype=np.float64)

    def steps_to(self, stop: float | str) -> Fraction:
        """(stop - start) / step, exactly: a whole number when the step divides the run."""
        return (exact(stop) * self.denominator - self.start_ticks) / self.step_ticks


def whole_multiple(value: float | str, step: float | str) -> int | None:
    """value / step when it is a whole number >= 1 exactly in the written decimals, else None."""
    ratio = exact(value) / exact(step)
    return int(ratio) if ratio.denominator == 1 and ratio >= 1 else None


def close(a: float, b: float, h: float) -> bool:
    """Whether the times a and b [s] are one instant, on a step of h [s] (1e-9 of the step, at least 4 ulps)."""
    return abs(a - b) <= max(1e-9 * h, 4 * math.ulp(max(abs(a), abs(b))))


def off_grid(interval: float | Fraction, shift: float | Fraction, step: float) -> bool:
    """Whether a periodic clock's ticks (shift + k * interval [s] after the start) leave the grid of `step` [s],
    computed in the written decimals (cosim.master.time_grid.exact): no rounding."""
    h = exact(step)
    return any((value if isinstance(value, Fraction) else exact(value)) / h % 1 != 0 for value in (interval, shift))
