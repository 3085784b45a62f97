"""Metrics of one sweep run, computed from its record: the step metrics of cosim.analysis, `stable` (the
settling criterion of the stability scenarios), peak torque and actuator energy."""
from __future__ import annotations

import math

import numpy as np

from cosim.analysis.step_response import settles, step_metrics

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
    """{metric: value} of one run (float; `stable` is 1.0 or 0.0; NaN where a metric does not exist)."""
    def column(name: str) -> np.ndarray:  # an Integer or Boolean column as numbers (a Real's is not copied)
        return np.asarray(record[name], dtype=np.float64)

    t, q = record["time"], column(observe["response"])
    after = t >= step_time
    values: dict[str, float] = {}
    step = None
    if {"overshoot_pct", "peak_time_s", "settling_time_s", "damped_frequency"} & set(metrics):
        start = float(q[after][0])
        step = step_metrics(t[after] - step_time, q[after], target, start=start) if target != start else None
    for name in metrics:
        if name == "stable":
            values[name] = 1.0 if settles(t, q, target, settle["band"], settle["window"]) else 0.0
        elif name == "max_abs_torque":
            values[name] = float(np.max(np.abs(column(observe["torque"]))))
        elif name == "energy_J":
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged run's energy is inf or NaN, no warning
                power = np.abs(column(observe["actuator_torque"]) * column(observe["velocity"]))
                values[name] = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
        elif name == "final_error":
            values[name] = float(abs(q[-1] - target))
        else:
            field = {"overshoot_pct": "overshoot_pct", "peak_time_s": "peak_time", "settling_time_s": "settling_time",
                     "damped_frequency": "damped_frequency"}[name]
            value = getattr(step, field) if step is not None else None
            values[name] = math.nan if value is None else float(value)
    return values
