"""Rules that cannot fail, or cannot pass, found before anything runs: a check that no measurement can fail is no
check, and one that no measurement can pass is a typo. Each finding is (key, value, why) for a one-line refusal.

The rule: a rule is judged against the values its metric can take in any run of this scenario (`domain`,
catalog.metric_range: e.g. overshoot in [-100, 1e4] %, times within [0, stop_time] s, coherence in [0, 1]).
- bounds (min/max, near +- tol) that cover the whole domain, or that leave none of it (min > max, max below its
  least value);
- a tolerance at least the domain's width (hi - lo): near {run: X} / near: predicted (the centre lies in the
  domain), converged (the change between two values of the domain), a spread's max (max - min of such values);
- where the domain is open (a metric with no physical bound: energy, torque, hosts_agree's |q| difference), a
  number beyond LARGEST in magnitude, the last resort; an rtol beyond LARGEST_RTOL;
- a spread ratio of a controller over itself (always 1) or above LARGEST_RATIO (10^6: two spreads each
  resolved to 10^-6 of the range, the 6 significant digits reports show, have no larger finite ratio);
- a run compared with itself: near {run: X} or min/max {run: X} when X is the only run selected;
- a spread over fewer than two runs (always 0); a monotonic rule without two runs to order. (Two runs with the
  same name, e.g. inertias [0.2, 0.2], are refused where the runs are listed, cosim.checks.spec.)
"""
from __future__ import annotations

import math

from cosim.checks.catalog import METRIC_RANGE

LARGEST = 1e12        # open domains only: |bound|, |tolerance| above this says nothing about any metric here
LARGEST_RATIO = 1e6   # a spread ratio above this: beyond what two spreads shown to 6 digits can differ by
LARGEST_RTOL = 100.0  # a relative tolerance of 100 (10 000 %) already allows almost anything
SPREAD_RANGE = (0.0, math.inf)   # max - min, and a ratio of two spreads


def _g(x: float) -> str:
    return f"{x:g}"


def _shown(value) -> str:
    return f"run {value['run']}" if isinstance(value, dict) else str(value)


def _is_number(value) -> bool:
    return isinstance(value, float)


def _too_large(params: dict, keys: dict, domain: tuple = (-math.inf, math.inf)) -> tuple | None:
    """A number beyond LARGEST where the domain is open (a bounded domain is judged by its range instead)."""
    for name, key in keys.items():
        value = params.get(name)
        if _is_number(value):
            limit = LARGEST_RTOL if name == "rtol" else LARGEST if _width(domain) == math.inf else math.inf
            if abs(value) > limit:
                return key, value, (f"is beyond {_g(limit)} in magnitude, larger than any value a metric takes here, "
                                    f"so it bounds nothing and the check cannot fail")
    return None


def _interval(low, high, domain: tuple, keys: tuple, what: str) -> tuple | None:
    """low/high: numbers or None (no bound, or one not known before the run)."""
    lo, hi = domain
    if low is not None and high is not None and low > high:
        return keys[0], low, f"is above {keys[1].rsplit('.', 1)[-1]} = {_g(high)}: no value can pass"
    if high is not None and high < lo:
        return keys[1], high, f"is below {_g(lo)}, the least {what} can be: no value can pass"
    if low is not None and low > hi:
        return keys[0], low, f"is above {_g(hi)}, the most {what} can be: no value can pass"
    return None


def _covers(low, high, domain: tuple) -> bool:
    """The bounds (None: open on that side) hold every value of the domain."""
    lo, hi = domain
    return (low is None or low <= lo) and (high is None or high >= hi)


def _width(domain: tuple) -> float:
    return domain[1] - domain[0]


def _wider(value, domain: tuple, key: str, what: str, metric: str | None) -> tuple | None:
    """A tolerance (or spread bound) at least the domain's width: no two values of the domain differ by more."""
    width = _width(domain)
    if _is_number(value) and width < math.inf and value >= width:
        return key, value, (f"is at least the width {_g(width)} of {metric}'s range {_range_text(domain)}, so "
                            f"{what} is always within it: the check cannot fail")
    return None


def _range_text(domain: tuple) -> str:
    return f"[{_g(domain[0])}, {_g(domain[1])}]"


def problem(rule: str, metric: str | None, params: dict, key: str, selected: list,
            domain: tuple | None = None) -> tuple | None:
    """(key, value, why) when the rule cannot fail or cannot pass, else None; `selected`: the runs it applies to
    (catalog.Run), `key` the entry's place in its file (e.g. 'expect[2]'), `domain` the values the metric can take
    in this scenario (catalog.metric_range; default METRIC_RANGE's)."""
    if domain is None:
        domain = METRIC_RANGE.get(metric, (-math.inf, math.inf))
    what = metric or "the value"
    only = selected[0].name if len(selected) == 1 else None
    if rule in ("converged", "hosts_agree"):
        if rule == "hosts_agree":      # a difference of traces q [rad], not of the metric
            domain = (-math.inf, math.inf)
        return (_too_large(params, {"tol": f"{key}.{rule}"}, domain)
                or _wider(params["tol"], domain, f"{key}.{rule}", "the change between two of its values", metric))
    if rule == "bounds":
        keys = {"min": f"{key}.min", "max": f"{key}.max"}
        found = _too_large(params, keys, domain)
        if found:
            return found
        low, high = (params.get(b) if _is_number(params.get(b)) else None for b in ("min", "max"))
        found = _interval(low, high, domain, (keys["min"], keys["max"]), what)
        if found:
            return found
        sides = [b for b in ("min", "max") if b in params]
        vacuous = [b for b in sides if (_is_number(params[b]) and _covers(params[b] if b == "min" else None,
                                                                          params[b] if b == "max" else None,
                                                                          domain))
                   or (isinstance(params[b], dict) and params[b]["run"] == only)]
        if vacuous == sides:
            b = sides[-1]
            if isinstance(params[b], dict):
                return f"{key}.{b}", params[b], f"compares the only run selected, {only}, with itself: it cannot fail"
            shown = f"[{_g(low if low is not None else -math.inf)}, {_g(high if high is not None else math.inf)}]"
            return (f"{key}.{b}", params[b], f"reaches the end of {metric}'s range {_range_text(domain)}, so "
                                             f"{shown} holds every value and the check cannot fail")
        return None
    if rule == "near":
        tolerance = "tol" if "tol" in params else "rtol"
        found = _too_large(params, {"near": f"{key}.near", tolerance: f"{key}.{tolerance}"}, domain)
        if found:
            return found
        centre = params["near"]
        if isinstance(centre, dict) and centre["run"] == only:
            return f"{key}.near", centre, f"compares the only run selected, {only}, with itself: it cannot fail"
        if not _is_number(centre) and tolerance == "tol":   # predicted or a run's value: a value of the domain
            found = _wider(params["tol"], domain, f"{key}.tol", f"any value's distance to {_shown(centre)}",
                           metric)
            if found:
                return found
        if _is_number(centre):
            width = params["tol"] if "tol" in params else params["rtol"] * abs(centre)
            low, high = centre - width, centre + width
            found = _interval(low, high, domain, (f"{key}.near", f"{key}.near"), what)
            if found:
                return f"{key}.near", centre, (f"with +- {_g(width)} lies outside {_range_text(domain)}, the "
                                               f"values {metric} can take: no value can pass")
            if _covers(low, high, domain):
                return (f"{key}.{tolerance}", params[tolerance],
                        f"makes {_g(centre)} +- {_g(width)}, which holds every value {metric} can take, "
                        f"{_range_text(domain)}: the check cannot fail")
        return None
    if rule in ("spread", "spread_ratio"):
        keys = {"min": f"{key}.{rule}.min", "max": f"{key}.{rule}.max"}
        if rule == "spread_ratio" and params["of"][0] == params["of"][1]:
            return (f"{key}.spread_ratio.of", params["of"], "divides a spread by itself: the ratio is always 1 "
                                                            "and the check cannot fail")
        if rule == "spread_ratio":
            for name in ("min", "max"):
                if abs(params.get(name, 0.0)) > LARGEST_RATIO:
                    return (keys[name], params[name], f"is beyond {_g(LARGEST_RATIO)}, more than two spreads shown "
                                                      f"to 6 digits can differ by: it bounds nothing")
        found = _too_large(params, keys, domain if rule == "spread" else SPREAD_RANGE) or _interval(params.get("min"), params.get("max"), SPREAD_RANGE,
                                                      (keys["min"], keys["max"]), f"a {rule.replace('_', ' ')}")
        if found:
            return found
        if rule == "spread":
            found = _wider(params.get("max"), domain, keys["max"], "the spread of its values", metric)
            if found:
                return found
            if _is_number(params.get("min")) and params["min"] > _width(domain):
                return (keys["min"], params["min"], f"is above the width {_g(_width(domain))} of {metric}'s range "
                                                    f"{_range_text(domain)}: no spread can reach it, no value can pass")
        if rule == "spread" and len(selected) < 2:
            return (f"{key}.spread", {b: params[b] for b in ("min", "max") if b in params},
                    f"selects {len(selected)} run; a spread needs two or more (of one run it is always 0)")
        if rule == "spread_ratio":
            for controller in params["of"]:
                n = sum(r.fields.get("controller") == controller for r in selected)
                if n < 2:
                    return (f"{key}.spread_ratio.of", params["of"],
                            f"selects {n} {controller} run{'s' if n != 1 else ''}; a spread needs two or more")
        if _covers(params.get("min"), params.get("max"), SPREAD_RANGE):
            return (f"{key}.{rule}.min", params["min"], f"a {rule.replace('_', ' ')} is never below 0, so this "
                                                        f"bound alone cannot fail")
        return None
    if rule == "monotonic":
        sequences: dict = {}
        for r in selected:
            others = tuple(sorted((k, v) for k, v in r.fields.items() if k != params["along"]))
            sequences.setdefault(others, set()).add(r.fields[params["along"]])
        if all(len(values) < 2 for values in sequences.values()):
            return (f"{key}.monotonic", params["direction"], f"has no two selected runs that differ only in "
                                                             f"{params['along']}, so there is nothing to order: "
                                                             f"it cannot pass")
        return None
    return None
