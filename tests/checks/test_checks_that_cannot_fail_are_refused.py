"""A rule that no measurement can fail (or none can pass) is refused before anything runs, in one line naming the
file, the key, the value and why; each refusal has a contrast, one step inside the limit, that is accepted and
can fail. At evaluation a NaN metric fails every rule, and a run compared with itself is SKIP, not PASS."""
import math
import random

import numpy as np
import pytest

from cosim.checks.catalog import METRIC_RANGE, METRICS
from cosim.checks.evaluate import evaluate
from cosim.checks.execute import RunRecord
from cosim.checks.spec import ExpectationError, read_expectations
from cosim.checks.vacuous import LARGEST, LARGEST_RATIO, LARGEST_RTOL

STEP = {"name": "S", "kind": "step", "inertias": [1.0, 2.0], "target": 1.0, "nominal_inertia": 1.0,
        "simulation": {"step": 1e-3, "stop_time": 1.0},
        "cases": [{"name": "A", "pd": {"k": 1.0, "b": 0.5}, "phd": {"k": 1.0, "beta": 0.5}}]}
FREQUENCY = {"name": "F", "kind": "frequency"}
HYSTERESIS = {"name": "H", "kind": "hysteresis",
              "settings": [{"name": "a", "k": 1.0, "beta": 0.5, "delta": 0.1, "nu": 0.1},
                           {"name": "b", "k": 2.0, "beta": 0.5, "delta": 0.1, "nu": 0.1}]}
SOURCE = "dir with space/s.yaml"


def read(scenario: dict, entry: dict):
    return read_expectations({**scenario, "expect": [entry]}, SOURCE)


def refused(scenario: dict, entry: dict, key: str, *words) -> str:
    with pytest.raises(ExpectationError) as caught:
        read(scenario, entry)
    text = str(caught.value)
    assert text.startswith(f"{SOURCE}: expect[0].{key}: "), text
    assert "\n" not in text and all(w in text for w in words), text
    return text


RNG = random.Random(25)
HUGE = [LARGEST * f for f in (1.0 + 1e-9, 10.0, RNG.uniform(2, 9) * 1e100)] + [1e300, 1e308]


@pytest.mark.parametrize("huge", HUGE)
@pytest.mark.parametrize("entry,key", [   # energy_J: a metric without a physical bound, judged by LARGEST
    ({"metric": "energy_J", "near": 30.0, "tol": "{x}"}, "tol"),
    ({"metric": "energy_J", "max": "{x}"}, "max"),
    ({"metric": "energy_J", "min": "{-x}", "max": "{x}"}, "min"),
    ({"metric": "energy_J", "converged": "{x}"}, "converged"),
    ({"hosts_agree": "{x}"}, "hosts_agree"),
    ({"metric": "energy_J", "spread": {"max": "{x}"}}, "spread.max"),
])
def test_numbers_beyond_any_metric_of_open_range_are_refused(entry, key, huge):
    refused(STEP, _fill(entry, huge), key, f"{huge:g}", "cannot fail")
    assert read(STEP, _fill(entry, LARGEST))  # the contrast: the largest allowed magnitude is read (and can fail)


def _fill(value, x: float):
    if isinstance(value, dict):
        return {k: _fill(v, x) for k, v in value.items()}
    return {"{x}": x, "{-x}": -x}.get(value, value) if isinstance(value, str) else value


def test_relative_tolerance_beyond_its_limit_is_refused():
    refused(STEP, {"metric": "overshoot_pct", "near": "predicted", "rtol": LARGEST_RTOL * 1.5}, "rtol",
            "cannot fail")
    assert read(STEP, {"metric": "overshoot_pct", "near": "predicted", "rtol": LARGEST_RTOL})


@pytest.mark.parametrize("low,high", [(5.0, 4.0), (1e-9, 0.0), (-1.0, -2.0), (RNG.uniform(10, 20), 9.0)])
def test_min_above_max_is_refused(low, high):
    refused(STEP, {"metric": "overshoot_pct", "min": low, "max": high}, "min", f"{low:g}", "no value can pass")
    refused(STEP, {"metric": "overshoot_pct", "spread": {"min": low, "max": high}}, "spread", "above")
    assert read(STEP, {"metric": "overshoot_pct", "min": high, "max": low})


BOUNDED = sorted(m for m in METRIC_RANGE if any(m in METRICS[k] for k in ("step", "frequency")))


@pytest.mark.parametrize("metric", BOUNDED)
def test_bounds_that_hold_every_value_of_the_metric_are_refused(metric):
    scenario = STEP if metric in METRICS["step"] else FREQUENCY
    lo, hi = METRIC_RANGE[metric]
    if metric in ("peak_time_s", "settling_time_s"):
        hi = STEP["simulation"]["stop_time"]     # an instant of the run
    refused(scenario, {"metric": metric, "min": lo}, "min", "cannot fail")
    refused(scenario, {"metric": metric, "min": lo - 3.5}, "min", "cannot fail")
    refused(scenario, {"metric": metric, "max": lo - 0.25}, "max", "no value can pass")
    if math.isfinite(hi):
        refused(scenario, {"metric": metric, "max": hi}, "max", "cannot fail")
        refused(scenario, {"metric": metric, "min": lo, "max": hi + 1.0}, "max", "cannot fail")
        refused(scenario, {"metric": metric, "min": hi + 0.5}, "min", "no value can pass")
        refused(scenario, {"metric": metric, "near": (lo + hi) / 2, "tol": (hi - lo) / 2}, "tol", "cannot fail")
        assert read(scenario, {"metric": metric, "max": hi * 0.999})
        assert read(scenario, {"metric": metric, "near": (lo + hi) / 2, "tol": (hi - lo) / 2 * 0.99})
    # contrasts: a bound inside the range can fail
    assert read(scenario, {"metric": metric, "min": lo + 1e-6})
    assert read(scenario, {"metric": metric, "max": lo + 1e-6})
    assert read(scenario, {"metric": metric, "min": lo - 3.5, "max": lo + min(2.0, (hi - lo) / 2)})


def test_a_metric_of_any_real_value_takes_any_finite_bound_within_the_limit():
    assert read(STEP, {"metric": "energy_J", "max": LARGEST})
    assert read(STEP, {"metric": "overshoot_pct", "min": -50.0, "max": 50.0})


# overshoot is 100 (peak/step - 1) with the peak at least the start (>= -100 %) and, for a loop that has not
# diverged, at most 100 steps (<= 1e4 %): width 10 100 %. A tolerance of that width holds every value.
OVERSHOOT = (-100.0, 1e4)


@pytest.mark.parametrize("entry,key", [
    ({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "near": "predicted", "tol": "{w}"}, "tol"),
    ({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "near": {"run": "A/PD/1"}, "tol": "{w}"}, "tol"),
    ({"metric": "overshoot_pct", "converged": "{w}"}, "converged"),
    ({"metric": "overshoot_pct", "spread": {"max": "{w}"}}, "spread.max"),
    ({"metric": "overshoot_pct", "min": "{-w}", "max": "{w}"}, "max"),
    ({"metric": "overshoot_pct", "near": 30.0, "tol": "{w}"}, "tol"),
])
@pytest.mark.parametrize("factor", [1.0, 1.5, 1e7, 1e7 * 1.0e4 / 1.01e4])  # the last: the attacker's 1e11
def test_tolerances_that_cover_the_metrics_physical_range_are_refused(entry, key, factor):
    width = OVERSHOOT[1] - OVERSHOOT[0]
    big = {"{w}": width * factor, "{-w}": -width * factor}
    refused(STEP, _fill_map(entry, big), key, "cannot fail")
    small = {"{w}": width * 0.4, "{-w}": -width * 0.4}   # the contrast: a tolerance inside the range can fail
    assert read(STEP, _fill_map(entry, small))


def _fill_map(value, table: dict):
    if isinstance(value, dict):
        return {k: _fill_map(v, table) for k, v in value.items()}
    return table.get(value, value) if isinstance(value, str) else value


def test_times_are_bounded_by_the_stop_time():
    stop = STEP["simulation"]["stop_time"]
    for metric in ("peak_time_s", "settling_time_s"):
        refused(STEP, {"metric": metric, "max": stop}, "max", "cannot fail")
        refused(STEP, {"metric": metric, "spread": {"max": stop}}, "spread.max", "cannot fail")
        refused(STEP, {"metric": metric, "min": stop + 1e-3}, "min", "no value can pass")
        assert read(STEP, {"metric": metric, "max": stop * 0.9})
        longer = {**STEP, "simulation": {**STEP["simulation"], "stop_time": 2 * stop}}
        assert read(longer, {"metric": metric, "max": stop})   # the same bound can fail in a longer run


def test_a_spread_ratio_of_a_controller_over_itself_or_beyond_its_limit_is_refused():
    refused(STEP, {"metric": "overshoot_pct", "spread_ratio": {"of": ["PHD", "PHD"], "max": 1.5}},
            "spread_ratio.of", "always 1")
    refused(STEP, {"metric": "overshoot_pct", "spread_ratio": {"of": ["PD", "PHD"], "max": LARGEST_RATIO * 1.01}},
            "spread_ratio.max", "bounds nothing")
    assert read(STEP, {"metric": "overshoot_pct", "spread_ratio": {"of": ["PD", "PHD"], "max": LARGEST_RATIO}})
    assert read(STEP, {"metric": "overshoot_pct", "spread_ratio": {"of": ["PHD", "PD"], "max": 1.5}})


@pytest.mark.parametrize("inertias", [[1.0, 1.0], [0.2, 0.2000000000000001], [1.0, 2.0, 1.0]])
def test_a_run_made_twice_is_refused(inertias):
    with pytest.raises(ExpectationError) as caught:
        read({**STEP, "inertias": inertias}, {"metric": "overshoot_pct", "spread": {"max": 0.5}})
    assert str(caught.value).startswith(f"{SOURCE}: inertias: ") and "twice" in str(caught.value)
    twin = {**STEP, "cases": STEP["cases"] * 2}
    with pytest.raises(ExpectationError, match=r": cases: .*twice"):
        read(twin, {"metric": "overshoot_pct", "spread": {"max": 0.5}})
    assert read({**STEP, "inertias": [1.0, 1.001]}, {"metric": "overshoot_pct", "spread": {"max": 0.5}})


def test_a_run_compared_with_itself_when_it_is_the_only_run_is_refused():
    one = {"setting": "a"}
    for rule in ({"near": {"run": "a"}, "tol": 0.1}, {"min": {"run": "a"}}, {"max": {"run": "a"}},
                 {"min": {"run": "a"}, "max": {"run": "a"}}):
        key = "near" if "near" in rule else "max" if "max" in rule else "min"
        refused(HYSTERESIS, {"metric": "dissipated_energy_J", "where": one, **rule}, key, "itself")
        assert read(HYSTERESIS, {"metric": "dissipated_energy_J", "where": {"setting": "b"}, **rule})
    # one side vacuous, the other a real bound: kept
    assert read(HYSTERESIS, {"metric": "dissipated_energy_J", "where": one, "min": {"run": "a"}, "max": 3.0})


def test_a_spread_over_one_run_and_order_without_two_runs_are_refused():
    one = {"controller": "PHD", "inertia": 1.0}
    refused(STEP, {"metric": "overshoot_pct", "where": one, "spread": {"max": 1.0}}, "spread", "1 run")
    assert read(STEP, {"metric": "overshoot_pct", "where": {"controller": "PHD"}, "spread": {"max": 1.0}})
    refused(STEP, {"metric": "overshoot_pct", "where": {"inertia": 1.0}, "spread_ratio": {"of": ["PHD", "PD"],
                                                                                         "max": 0.5}},
            "spread_ratio.of", "1 PHD run")
    refused(STEP, {"metric": "overshoot_pct", "where": one, "monotonic": "increasing"}, "monotonic",
            "cannot pass")
    assert read(STEP, {"metric": "overshoot_pct", "where": {"controller": "PHD"}, "monotonic": "increasing"})
    refused(STEP, {"metric": "overshoot_pct", "spread": {"min": 0.0}}, "spread.min", "cannot fail")
    refused(STEP, {"metric": "overshoot_pct", "spread": {"max": -0.5}}, "spread.max", "no value can pass")
    assert read(STEP, {"metric": "overshoot_pct", "spread": {"min": 1e-3}})


def _records(values: dict, source="s.yaml"):
    t = np.arange(5) * 1e-3
    return {(source, "base", "master"): [
        RunRecord(name, {"setting": name}, "master", {"dissipated_energy_J": v}, {"dissipated_energy_J": 1.0},
                  (t, t)) for name, v in values.items()]}


def _verdicts(entry: dict, values: dict):
    es = read_expectations({**HYSTERESIS, "expect": [entry]}, "s.yaml")
    return evaluate(es, _records(values), ("master",))


@pytest.mark.parametrize("entry", [
    {"metric": "dissipated_energy_J", "min": -5.0, "max": 5.0},
    {"metric": "dissipated_energy_J", "near": 1.0, "tol": 1e6},
    {"metric": "dissipated_energy_J", "near": "predicted", "rtol": 50.0},
    {"metric": "dissipated_energy_J", "where": {"setting": "b"}, "min": {"run": "a"}},
    {"metric": "dissipated_energy_J", "spread": {"max": 1e9}},
])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_nan_or_infinite_metric_fails_every_rule(entry, bad):
    assert {v.status for v in _verdicts(entry, {"a": 1.0, "b": 1.5})} == {"PASS"}
    failing = _verdicts(entry, {"a": bad, "b": bad})
    assert failing and {v.status for v in failing} == {"FAIL"}, failing


def test_a_run_compared_with_itself_among_others_is_skip_not_pass():
    entry = {"metric": "dissipated_energy_J", "near": {"run": "a"}, "tol": 0.1}
    by_run = {v.run: v for v in _verdicts(entry, {"a": 1.0, "b": 1.05})}
    assert by_run["a"].status == "SKIP" and "itself" in by_run["a"].message
    assert by_run["b"].status == "PASS"
    assert _verdicts(entry, {"a": 1.0, "b": 1.2})[1].status == "FAIL"   # the contrast: b can fail
    half = {"metric": "dissipated_energy_J", "min": {"run": "a"}, "max": 1.1}
    by_run = {v.run: v for v in _verdicts(half, {"a": 1.0, "b": 1.05})}
    assert by_run["a"].status == "PASS" and by_run["a"].bound == "[-inf, 1.1]"
    assert {v.run: v.status for v in _verdicts(half, {"a": 1.2, "b": 1.05})}["a"] == "FAIL"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_reference_or_prediction_without_a_finite_value_fails(bad):
    """min: {run: a} with a's value -inf, or near: predicted at +-inf with rtol, would hold every value."""
    t = np.arange(5) * 1e-3
    data = {("s.yaml", "base", "master"): [
        RunRecord(name, {"setting": name}, "master", {"dissipated_energy_J": v}, {"dissipated_energy_J": p}, (t, t))
        for name, v, p in (("a", bad, bad), ("b", 1.5, bad))]}
    for entry in ({"metric": "dissipated_energy_J", "where": {"setting": "b"}, "min": {"run": "a"}},
                  {"metric": "dissipated_energy_J", "where": {"setting": "b"}, "near": "predicted", "rtol": 0.5}):
        es = read_expectations({**HYSTERESIS, "expect": [entry]}, "s.yaml")
        assert [v.status for v in evaluate(es, data, ("master",))] == ["FAIL"], entry


STABILITY = {"name": "T", "kind": "stability", "controllers": {"PHD": {}, "PD": {}},
             "bandwidth_hz": {"low": 1.0, "high": 60.0, "iterations": 8},
             "delay_s": {"low": 0.0, "high": 0.06, "iterations": 8}}


@pytest.mark.parametrize("metric,low,high", [("lowest_bandwidth_hz", 1.0, 60.0), ("largest_delay_s", 0.0, 0.06)])
def test_a_stability_boundary_is_bounded_by_its_search_bracket(metric, low, high):
    """Bisection returns a value of [low, high] (or none): a bound holding the whole bracket cannot fail."""
    refused(STABILITY, {"metric": metric, "min": low, "max": high}, "max", "cannot fail")
    refused(STABILITY, {"metric": metric, "max": high}, "max", "cannot fail")
    refused(STABILITY, {"metric": metric, "min": high * 1.01}, "min", "no value can pass")
    refused(STABILITY, {"metric": metric, "spread": {"max": high - low}}, "spread.max", "cannot fail")
    refused(STABILITY, {"metric": metric, "spread": {"min": (high - low) * 1.01}}, "spread.min", "no value can pass")
    assert read(STABILITY, {"metric": metric, "spread": {"min": (high - low) * 0.99}})
    assert read(STABILITY, {"metric": metric, "max": high * 0.9})
    assert read(STABILITY, {"metric": metric, "spread": {"max": (high - low) * 0.5}})


def test_two_hysteresis_settings_of_one_name_are_refused():
    twice = {**HYSTERESIS, "settings": [HYSTERESIS["settings"][0]] * 2}
    with pytest.raises(ExpectationError, match=r"^dir with space/s.yaml: settings: makes the run 'a' twice"):
        read(twice, {"metric": "dissipated_energy_J", "spread": {"max": 1.0}})
    assert read(HYSTERESIS, {"metric": "dissipated_energy_J", "spread": {"max": 1.0}})
