"""Measurements on a step response q(t) toward a target: overshoot, peak time, damped frequency, settling time."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class StepMetrics:
    """overshoot_pct [%] of the step size; peak_time [s] of the first maximum; damped_frequency [rad/s] from
    the first two crossings of the target (half a damped period apart); settling_time [s]: after it the response
    stays within `band` of the step size (None: not settled within the record)."""

    overshoot_pct: float
    peak_time: float
    damped_frequency: float | None
    settling_time: float | None

    def as_dict(self) -> dict:
        return asdict(self)


def step_metrics(t: np.ndarray, q: np.ndarray, target: float, start: float = 0.0, band: float = 0.02) -> StepMetrics:
    """Metrics of the response q(t) [rad] from `start` toward `target` (t [s] increasing)."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    size = target - start
    if size == 0.0:
        raise ValueError("the step size target - start is 0; nothing to measure")
    x = (q - start) / size  # normalised: 0 -> 1
    peak = int(np.argmax(x))
    overshoot = 100.0 * (x[peak] - 1.0)
    error = x - 1.0
    crossings = _crossings(t, error)
    frequency = math.pi / (crossings[1] - crossings[0]) if len(crossings) >= 2 else None
    outside = np.nonzero(np.abs(error) > band)[0]
    if len(outside) == 0:
        settling = float(t[0])
    elif outside[-1] == len(t) - 1:
        settling = None
    else:
        settling = float(t[outside[-1] + 1])
    return StepMetrics(float(overshoot), float(t[peak]), frequency, settling)


def settles(t: np.ndarray, q: np.ndarray, target: float, band: float, window: float) -> bool:
    """The stability criterion of the hardware-like loop: over the last `window` seconds [s] of the record, q
    stays finite and within band * |target| of the target (a loop that still rings or diverges fails it)."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    error = np.abs(q[t >= t[-1] - window] - target)
    return bool(np.all(np.isfinite(error)) and error.max() <= band * abs(target))


def _crossings(t: np.ndarray, e: np.ndarray) -> list[float]:
    """Times where e changes sign, linearly interpolated between samples."""
    sign = np.sign(e)
    idx = np.nonzero((sign[:-1] * sign[1:] < 0))[0]
    return [float(t[i] - e[i] * (t[i + 1] - t[i]) / (e[i + 1] - e[i])) for i in idx]
