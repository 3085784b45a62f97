"""A signal's values on a whole array of grid times at once, equal bit for bit to calling it at each time.

The compiled loop evaluates every signal on a chunk of the grid before running the chunk. The data signals of
cosim.master.signals get a numpy form that repeats their scalar arithmetic operation for operation (numpy's elementwise
+ - * / and comparisons round exactly like Python's floats; max/min are written as the comparisons Python's
max/min make, so even the sign of a zero agrees); sin and expm1 stay the math module's, mapped over the array,
since numpy's may round differently. Any other callable is called once per time."""
from __future__ import annotations

import math

import numpy as np

from cosim.master.signals import EPS, Chirp, Constant, Ramp, Sine, Step, Table


def _reached(t: np.ndarray, instant: float) -> np.ndarray:
    return t >= instant - EPS * max(1.0, abs(instant))


def _clip(x: np.ndarray, low: float, high: float) -> np.ndarray:
    """min(max(x, low), high) as Python computes it: max keeps x unless low > x, min keeps it unless high < it."""
    x = np.where(low > x, low, x)
    return np.where(high < x, high, x)


def _mapped(function, x: np.ndarray) -> np.ndarray:
    return np.fromiter(map(function, x.tolist()), dtype=np.float64, count=len(x))


def _constant(s: Constant, t):
    return np.full(len(t), float(s.value))


def _step(s: Step, t):
    return np.where(_reached(t, s.time), float(s.after), float(s.before))


def _ramp(s: Ramp, t):
    return float(s.offset) + float(s.slope) * _clip(t - float(s.start_time), 0.0, float(s.duration))


def _sine(s: Sine, t):
    inside = _reached(t, s.start_time)
    x = float(s.omega) * (t[inside] - float(s.start_time)) + float(s.phase)
    out = np.full(len(t), float(s.offset))
    out[inside] = float(s.offset) + float(s.amplitude) * _mapped(math.sin, x)
    return out


def _chirp(s: Chirp, t):
    tau = t - float(s.start_time)
    inside = ~((tau < 0.0) | (tau > float(s.duration)))
    tau = tau[inside]
    w0, w1 = float(s.omega0), float(s.omega1)
    if s.sweep == "linear":
        phase = w0 * tau + 0.5 * (w1 - w0) / float(s.duration) * tau * tau
    else:
        rate = math.log(w1 / w0) / float(s.duration)
        phase = w0 / rate * _mapped(math.expm1, rate * tau) if rate else w0 * tau
    out = np.zeros(len(t))
    out[inside] = float(s.amplitude) * _mapped(math.sin, phase)
    return out


def _table(s: Table, t):  # searchsorted(side='right') is bisect_right
    times = np.array(s.times, dtype=np.float64)
    values = np.array([float(v) for v in s.values])
    i = np.searchsorted(times, t + EPS * np.where(np.abs(t) > 1.0, np.abs(t), 1.0), side="right") - 1
    out = values[np.clip(i, 0, None)]
    if s.interpolation == "linear":
        between = (i >= 0) & (i < len(times) - 1)
        j = i[between]
        t0, t1, v0, v1 = times[j], times[j + 1], values[j], values[j + 1]
        w0 = (t1 - t[between]) / (t1 - t0)
        out[between] = w0 * v0 + (1 - w0) * v1
    out[t <= times[0]] = values[0]  # at or before the first time its first row, as the scalar call
    return out


VECTORIZED = {Constant: _constant, Step: _step, Ramp: _ramp, Sine: _sine, Chirp: _chirp, Table: _table}


def signal_on_grid(signal, times: np.ndarray) -> np.ndarray:
    """signal(t) for every t of the float64 array `times`, as float64."""
    form = VECTORIZED.get(type(signal))
    if form is not None and len(times):
        return form(signal, np.asarray(times, dtype=np.float64))
    return np.array([signal(t) for t in np.asarray(times).tolist()], dtype=np.float64).reshape(len(times))
