"""Metrics of one sweep run, computed from its record: the step metrics of cosim.analysis, `stable` (the
settling criterion of the stability scenarios), peak torque and actuator energy.

Two forms give the same floats bit for bit: numpy's, each metric with only the array operations its definition
needs, in the order of `cosim.analysis.step_response`'s functions; and where numba is already loaded (sweeps
running the compiled loop), one compiled pass over the record (cosim.sweep.metrics_kernel) doing the same
floating-point operations in the same order."""
from __future__ import annotations

import math
import sys

import numpy as np

from cosim.analysis.step_response import damped_frequency, normalised, overshoot_and_peak, settles, settling_time

# name -> what it is; the units are in the name
METRICS = {
    "overshoot_pct": "step overshoot [%] of the step size",
    "peak_time_s": "time of the maximum after the step [s]",
    "settling_time_s": "time after which the response stays within 2 % of the step [s] (NaN: never)",
    "damped_frequency": "pi / time between the first two crossings of the target [rad/s] (NaN: fewer)",
    "stable": "1 if the response stays within settle.band of the target over the last settle.window s, else 0",
    "max_abs_torque": "max |commanded torque| [N.m] (observe.torque)",
    "energy_J": "actuator work integral of |actuator torque * velocity| dt [J]",
    "final_error": "|response - target| at the stop time [rad]",
}
STEP_METRICS = ("overshoot_pct", "peak_time_s", "settling_time_s", "damped_frequency")
SETTLING_BAND = 0.02  # of the step size, for settling_time_s
# computed by cosim.sweep.metrics_kernel; use_kernel: None where numba is loaded, True always, False never
COMPILED = STEP_METRICS + ("stable", "max_abs_torque", "energy_J")
use_kernel: bool | None = None
_KERNEL = None


def recorded_for(metrics, observe: dict) -> set[str]:
    """The variables these metrics read."""
    need = {observe["response"]}
    if "max_abs_torque" in metrics:
        need.add(observe["torque"])
    if "energy_J" in metrics:
        need |= {observe["actuator_torque"], observe["velocity"]}
    return need


def compute_metrics(record: np.ndarray, metrics, observe: dict, target: float, step_time: float,
                    settle: dict) -> dict[str, float]:
    """{metric: value} of one run (float; `stable` is 1.0 or 0.0; NaN where a metric does not exist). `record`:
    a structured array with `time` [s] (increasing, as the master records it) and the variables `recorded_for`
    names."""
    record = record.view(np.ndarray)  # columns without the result subclass's per-view bookkeeping
    with np.errstate(all="ignore"):  # a diverged run's metrics are inf or NaN: the values say it, not warnings
        kernel = _kernel() if len(record) >= 2 and any(n in COMPILED for n in metrics) else None
        values = _compiled_values(kernel, record, metrics, observe, target, step_time, settle) if kernel else None
        return values if values is not None else _values(record, metrics, observe, target, step_time, settle)


def _kernel():
    """cosim.sweep.metrics_kernel.one_pass when it is to be used (`use_kernel`, by default where numba is
    already loaded: a short run that never loaded numba does not pay its start-up for a few metrics), else None."""
    global _KERNEL
    if use_kernel is False or (use_kernel is None and "numba" not in sys.modules):
        return None
    if _KERNEL is None:
        try:
            from cosim.sweep import metrics_kernel
        except ImportError:  # numba is not installed
            return None
        _KERNEL = metrics_kernel.one_pass
    return _KERNEL


def _compiled_values(kernel, record, metrics, observe, target, step_time, settle) -> dict[str, float] | None:
    """compute_metrics with the COMPILED metrics from the kernel (final_error is one subtraction); None where the
    numpy forms must say what is wrong (no sample after the step, an empty settling window, an unknown name)."""
    if any(n not in METRICS for n in metrics):
        return None  # the numpy forms name it
    t, q = record["time"], _column(record, observe["response"])
    step = any(n in STEP_METRICS for n in metrics)
    stable, peak_torque, energy = "stable" in metrics, "max_abs_torque" in metrics, "energy_J" in metrics
    torque = _column(record, observe["torque"]) if peak_torque else t
    actuator_torque = _column(record, observe["actuator_torque"]) if energy else t
    velocity = _column(record, observe["velocity"]) if energy else t
    trapezoids = np.empty(len(t) - 1 if energy else 0)
    overshoot, peak, start, settled_at, crossings, first, second, count, within, largest = kernel(
        t, q, torque, actuator_torque, velocity, trapezoids, target, step_time, SETTLING_BAND,
        float(settle["band"]) * abs(target) if stable else 0.0, float(settle["window"]) if stable else 0.0,
        step, stable, peak_torque, energy)
    if (step and peak < 0 and math.isnan(start)) or (stable and count == 0):
        return None
    values = {"final_error": float(abs(q[-1] - target))} if "final_error" in metrics else {}
    if step and peak < 0:  # the step has size 0: no step metric exists
        values.update({name: math.nan for name in STEP_METRICS})
    elif step:
        values["overshoot_pct"] = overshoot
        values["peak_time_s"] = float(t[peak] - step_time)
        values["settling_time_s"] = float(t[settled_at] - step_time) if settled_at >= 0 else math.nan
        gap = second - first  # the damped frequency as cosim.analysis.step_response.damped_frequency gives it
        values["damped_frequency"] = math.nan if crossings < 2 else math.pi / gap if gap != 0.0 else math.inf
    if stable:
        values["stable"] = 1.0 if within else 0.0
    if peak_torque:
        values["max_abs_torque"] = largest
    if energy:
        values["energy_J"] = float(trapezoids.sum())
    return {name: values[name] for name in metrics}


def _values(record, metrics, observe, target, step_time, settle) -> dict[str, float]:
    t, q = record["time"], _column(record, observe["response"])
    step = _step_values(t, q, target, step_time, metrics) if any(n in STEP_METRICS for n in metrics) else {}
    values: dict[str, float] = {}
    for name in metrics:
        if name in step:
            values[name] = step[name]
        elif name == "stable":
            values[name] = 1.0 if settles(t, q, target, settle["band"], settle["window"]) else 0.0
        elif name == "max_abs_torque":
            values[name] = float(np.abs(_column(record, observe["torque"])).max())
        elif name == "energy_J":
            values[name] = _energy(t, _column(record, observe["actuator_torque"]), _column(record, observe["velocity"]))
        elif name == "final_error":
            values[name] = float(abs(q[-1] - target))
        else:
            raise ValueError(f"unknown metric {name!r}; the metrics are {sorted(METRICS)}")
    return values


def _column(record: np.ndarray, name: str) -> np.ndarray:
    """A recorded variable as float64 (an Integer or Boolean column converted; a Real's is not copied)."""
    return np.asarray(record[name], dtype=np.float64)


def _step_values(t: np.ndarray, q: np.ndarray, target: float, step_time: float, metrics) -> dict[str, float]:
    """The step metrics asked for, from the samples at t >= step_time (times from the step), measured from the
    first of them toward `target`; all NaN when that first sample is the target (a step of size 0)."""
    if step_time <= t[0]:  # a step at or before the first sample (t increasing): every sample is after it
        t_after, q_after = t, q
    else:
        after = t >= step_time
        t_after, q_after = t[after], q[after]
    start = float(q_after[0])
    if target == start:
        return {name: math.nan for name in STEP_METRICS}
    x = normalised(q_after, start, target)
    values = {}
    if "overshoot_pct" in metrics or "peak_time_s" in metrics:
        values["overshoot_pct"], peak = overshoot_and_peak(x)
        values["peak_time_s"] = float(t_after[peak] - step_time)
    if "settling_time_s" in metrics or "damped_frequency" in metrics:
        times = t_after - step_time if step_time != 0.0 else t_after  # t - 0.0 is t, bit for bit
        error = x - 1.0
        settling = settling_time(times, error, SETTLING_BAND) if "settling_time_s" in metrics else None
        frequency = damped_frequency(times, error) if "damped_frequency" in metrics else None
        values["settling_time_s"] = math.nan if settling is None else settling
        values["damped_frequency"] = math.nan if frequency is None else float(frequency)
    return values


def _energy(t: np.ndarray, torque: np.ndarray, velocity: np.ndarray) -> float:
    """Trapezoidal integral of |torque * velocity| over t [J]: sum(0.5 * (p[1:] + p[:-1]) * diff(t)), evaluated in
    that order (in place, no other temporaries)."""
    power = np.multiply(torque, velocity)
    np.abs(power, out=power)
    trapezoids = np.add(power[1:], power[:-1])
    np.multiply(0.5, trapezoids, out=trapezoids)
    np.multiply(trapezoids, np.subtract(t[1:], t[:-1]), out=trapezoids)
    return float(trapezoids.sum())
