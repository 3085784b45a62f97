"""Stability boundary of a step scenario: the lowest actuator bandwidth and the largest command delay at which a
controller still settles, found by bisection (assumes it settles above / below the boundary respectively)."""
from __future__ import annotations

import math

from cosim.analysis.step_response import settles as step_settles
from cosim.master.execution import PartialResultError
from cosim.experiments.step import step_response

TWO_PI = 2.0 * math.pi


def settles(fmus: dict, scenario: dict, params: dict, plant: dict) -> bool:
    """Did the step response stay within band * |target| of the target over the last `window` seconds?"""
    try:
        r = step_response(fmus, scenario, params, scenario["inertia"], plant)
    except PartialResultError:  # diverged until an FMU refused a non-finite value
        return False
    return step_settles(r["time"], r["plant.q"], scenario["target"], scenario["settle"]["band"],
                        scenario["settle"]["window"])


def bisect(ok, low: float, high: float, iterations: int, stable_above: bool) -> dict:
    """Boundary of ok(x) on [low, high]; stable_above: ok holds above the boundary (else below).

    Returns {'boundary': the last value found to settle (None if none), 'bracket': [low, high], 'evaluations'}."""
    stable_end, unstable_end = (high, low) if stable_above else (low, high)
    if not ok(stable_end):
        return {"boundary": None, "bracket": [low, high], "evaluations": 1, "note": "does not settle in the range"}
    if ok(unstable_end):
        return {"boundary": unstable_end, "bracket": [low, high], "evaluations": 2,
                "note": "settles over the whole range"}
    for _ in range(iterations):
        middle = 0.5 * (stable_end + unstable_end)
        if ok(middle):
            stable_end = middle
        else:
            unstable_end = middle
    return {"boundary": stable_end, "bracket": sorted([stable_end, unstable_end]), "evaluations": iterations + 2}


def run_stability(scenario: dict, fmus: dict) -> dict:
    results = {}
    bandwidth, delay = scenario["bandwidth_hz"], scenario["delay_s"]
    for name, params in scenario["controllers"].items():
        lowest_bandwidth = bisect(lambda hz: settles(fmus, scenario, params, {"sea_wn": TWO_PI * hz}),
                                  bandwidth["low"], bandwidth["high"], bandwidth["iterations"], stable_above=True)
        largest_delay = bisect(lambda s: settles(fmus, scenario, params, {"sea_delay": s}),
                               delay["low"], delay["high"], delay["iterations"], stable_above=False)
        results[name] = {"lowest_bandwidth_hz": lowest_bandwidth, "largest_delay_s": largest_delay}
    return {"scenario": scenario["name"], "kind": "stability", "stability": results}
