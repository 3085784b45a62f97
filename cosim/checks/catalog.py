"""What a scenario's checks can talk about, known before anything runs: the runs of each scenario kind (with the
fields that select them) and the metrics measured on each kind, with the ones that have a closed-form prediction.
"""
from __future__ import annotations

from dataclasses import dataclass, field

# metric -> unit, per scenario kind; PREDICTED: the metrics with a closed form ('near: predicted')
METRICS = {
    "step": {"overshoot_pct": "%", "peak_time_s": "s", "settling_time_s": "s", "damped_frequency": "rad/s",
             "final_error": "rad", "max_torque": "N.m", "energy_J": "J"},
    "system": {"overshoot_pct": "%", "peak_time_s": "s", "settling_time_s": "s", "damped_frequency": "rad/s",
               "final_error": "rad", "max_torque": "N.m", "energy_J": "J"},
    "stability": {"lowest_bandwidth_hz": "Hz", "largest_delay_s": "s"},
    "frequency": {"max_relative_error": "1", "median_relative_error": "1", "max_magnitude_error_pct": "%",
                  "max_phase_error_deg": "deg", "median_coherence": "1", "min_coherence": "1"},
    "hysteresis": {"dissipated_energy_J": "J"},
}
PREDICTED = {
    "step": {"overshoot_pct": "eq. (6) for PHD, eq. (11) for PD",
             "damped_frequency": "eq. (10) for PHD, eq. (11) for PD"},
    "hysteresis": {"dissipated_energy_J": "eq. (3)'s loop area 2 k beta a^2 plus nu's 4 nu a"},
}
# the values each metric can take (its definition bounds it): a bound that covers all of them cannot fail, one that
# leaves none cannot pass (cosim.checks.vacuous); metrics not listed take any real value
INF = float("inf")
METRIC_RANGE = {
    "peak_time_s": (0.0, INF), "settling_time_s": (0.0, INF), "damped_frequency": (0.0, INF),
    "final_error": (0.0, INF), "max_torque": (0.0, INF), "energy_J": (0.0, INF),          # abs() in each
    "lowest_bandwidth_hz": (0.0, INF), "largest_delay_s": (0.0, INF),
    "max_relative_error": (0.0, INF), "median_relative_error": (0.0, INF), "max_magnitude_error_pct": (0.0, INF),
    "max_phase_error_deg": (0.0, 180.0),                                                  # abs(angle) in degrees
    "median_coherence": (0.0, 1.0), "min_coherence": (0.0, 1.0),
    # 100 (peak / step - 1) with the peak at least the start value (-100 %); a peak above 100 times the step is a
    # diverged loop (stable: no names that), so the physical range stops at 1e4 %
    "overshoot_pct": (-100.0, 1e4),
}
TIMES = ("peak_time_s", "settling_time_s")   # instants of a run: within [0, stop_time]
SEARCHED = {"lowest_bandwidth_hz": "bandwidth_hz", "largest_delay_s": "delay_s"}   # bisected within [low, high]


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def metric_range(metric: str | None, scenario: dict) -> tuple:
    """The values `metric` can take in any run of this scenario: METRIC_RANGE, with the times of a run cut at its
    stop time [s] and a stability boundary cut to its search bracket [low, high]; (-inf, inf) for metrics not
    listed."""
    low, high = METRIC_RANGE.get(metric, (-INF, INF))
    stop = (scenario.get("simulation") or {}).get("stop_time")
    if metric in TIMES and _number(stop):
        high = min(high, float(stop))
    search = scenario.get(SEARCHED.get(metric, ""))
    if isinstance(search, dict) and _number(search.get("low")) and _number(search.get("high")):
        low, high = max(low, float(search["low"])), min(high, float(search["high"]))
    return low, high
FREQUENCY_RUNS = ("position_input", "position_input_ideal", "torque_input", "torque_input_hardware")
# kinds whose runs can be exported as SSP and run in ecos and libcosim
HOST_KINDS = ("step", "system")


@dataclass(frozen=True)
class Run:
    """One simulated run of a scenario: `name` as reports show it, `fields` what `where:` selects it by."""

    name: str
    fields: dict = field(default_factory=dict)


def _g(x: float) -> str:
    return f"{x:g}"


def runs_of(scenario: dict) -> list[Run]:
    """Every run the scenario makes, in the order its runner makes them."""
    kind = scenario["kind"]
    if kind == "step":
        return [Run(f"{case['name']}/{controller}/{_g(inertia)}",
                    {"case": case["name"], "controller": controller, "inertia": float(inertia)})
                for case in scenario["cases"] for controller in ("PHD", "PD") for inertia in scenario["inertias"]]
    if kind == "stability":
        return [Run(name, {"controller": name}) for name in scenario["controllers"]]
    if kind == "frequency":
        return [Run(name, {"input": name}) for name in FREQUENCY_RUNS]
    if kind == "hysteresis":
        return [Run(s["name"], {"setting": s["name"]}) for s in scenario["settings"]]
    if kind == "system":
        return [Run("response", {"variable": scenario["response"]["variable"]})]
    raise ValueError(f"no checks are defined for scenario kind {kind!r}")
