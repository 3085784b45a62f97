"""Measurements on a step response q(t) toward a target: overshoot, peak time, damped frequency, settling time.

Each measurement is also a function of its own on arrays (normalised response x, error x - 1), so that a caller
needing only some of them (a sweep's metrics) pays only for those; `step_metrics` composes them."""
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
    x = normalised(q, start, target)
    overshoot, peak = overshoot_and_peak(x)
    error = x - 1.0
    return StepMetrics(overshoot, float(t[peak]), damped_frequency(t, error), settling_time(t, error, band))


def normalised(q: np.ndarray, start: float, target: float) -> np.ndarray:
    """(q - start) / (target - start): 0 at the start, 1 at the target; ValueError for a step of size 0."""
    size = target - start
    if size == 0.0:
        raise ValueError("the step size target - start is 0; nothing to measure")
    return (q - start) / size


def overshoot_and_peak(x: np.ndarray) -> tuple[float, int]:
    """(overshoot [%] of the step size, index of the first maximum) of the normalised response x (NaN: the first
    NaN's index, overshoot NaN)."""
    peak = int(x.argmax())
    return float(100.0 * (x[peak] - 1.0)), peak


def settling_time(t: np.ndarray, error: np.ndarray, band: float) -> float | None:
    """The time [s] after which |error| <= band to the end of the record (error = x - 1 of the normalised
    response; t[0] if it never leaves the band, None if it is outside at the last sample)."""
    outside = np.flatnonzero(np.abs(error) > band)
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


def damped_frequency(t: np.ndarray, error: np.ndarray) -> float | None:
    """pi / (time between the first two crossings of the target) [rad/s]; None with fewer than two, inf when they
    interpolate to the same time (a sample a hair off the target between two far on either side)."""
    crossings = _crossings(t, error, first=2)
    if len(crossings) < 2:
        return None
    gap = crossings[1] - crossings[0]
    return math.pi / gap if gap != 0.0 else math.inf


def settles(t: np.ndarray, q: np.ndarray, target: float, band: float, window: float) -> bool:
    """The stability criterion of the hardware-like loop: over the last `window` seconds [s] of the record, q
    stays finite and within band * |target| of the target (a loop that still rings or diverges fails it)."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    largest = np.abs(q[t >= t[-1] - window] - target).max()  # NaN if any is NaN, inf if any is infinite
    return bool(math.isfinite(largest) and largest <= band * abs(target))


def _crossings(t: np.ndarray, e: np.ndarray, first: int | None = None) -> list[float]:
    """Times where e changes sign (the first `first` of them; all when None), linearly interpolated between
    samples."""
    sign = np.sign(e)
    idx = np.flatnonzero(sign[:-1] * sign[1:] < 0)[:first]
    return [float(t[i] - e[i] * (t[i + 1] - t[i]) / (e[i + 1] - e[i])) for i in idx]
