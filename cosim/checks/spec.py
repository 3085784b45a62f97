"""The `expect:` blocks of scenario files, read into Expectation objects; a bad entry is refused in one line that
names the file, the key, its value and what is allowed (with a did-you-mean for misspelt keys and names).

An entry (a mapping in a list under the scenario's `expect:`, or under a step case's `expect:`, which then selects
that case's runs) states one or more rules about one metric on the runs `where:` selects:

    - metric: overshoot_pct          # any metric of the kind (catalog.METRICS)
      where: {controller: PHD}       # run fields -> a value or a list of values; default: every run
      near: predicted                # a number, `predicted` (the paper's closed form), or {run: NAME}
      tol: 2.0                       # absolute tolerance (or rtol: relative); with near
      min: 0.0                       # bounds, inclusive: a number or {run: NAME} (that run's same metric)
      max: 60.0
      converged: 0.05                # halving the step changes the metric by less than this
      hosts_agree: 1.0e-9            # the response in every other host of `check --host` agrees with the
                                     # master's on Jacobi steps (max |q_host - q_master|; needs no metric)
      stable: true                   # step/system runs: the response settles (or, with false, does not)
      spread: {max: 1.5}             # group: max - min of the metric over the selected runs
      spread_ratio: {of: [PHD, PD], max: 0.5}   # group: spread of the first controller's runs / the second's
      monotonic: increasing          # group: strictly, along `along:` (default: inertia)
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field

from cosim.errors import ScenarioError
from cosim.checks.catalog import HOST_KINDS, METRICS, PREDICTED, runs_of

RUN_RULES = ("bounds", "near", "converged", "hosts_agree", "stable")
GROUP_RULES = ("spread", "spread_ratio", "monotonic")
ENTRY_KEYS = ("name", "where", "metric", "min", "max", "near", "tol", "rtol", "converged", "hosts_agree", "stable",
              "spread", "spread_ratio", "monotonic", "along")


class ExpectationError(ScenarioError):
    """An `expect:` entry cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Expectation:
    """One rule of one entry. `where` maps run fields to the allowed values; `params` holds the rule's numbers."""

    scenario: str
    source: str
    key: str                 # where in the file, e.g. "expect[2]" or "cases[0].expect[1]"
    name: str                # shown in reports; the user's `name:` or one made from the metric and rule
    rule: str
    metric: str | None
    where: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)

    @property
    def is_group(self) -> bool:
        return self.rule in GROUP_RULES


def _suggest(word: str, allowed) -> str:
    close = difflib.get_close_matches(str(word), [str(a) for a in allowed], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


class _Reader:
    def __init__(self, scenario: dict, source: str):
        self.scenario, self.source, self.kind = scenario, source, scenario["kind"]
        self.runs = runs_of(scenario)
        self.run_names = [r.name for r in self.runs]

    def fail(self, key: str, message: str):
        raise ExpectationError(f"{self.source}: {key}: {message}")

    def number(self, value, key: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f"must be a finite number, found {value!r}")
        if positive and value <= 0:
            self.fail(key, f"must be > 0, found {value!r}")
        return float(value)

    def reference(self, value, key: str, allow_predicted: bool, metric: str):
        """A bound: a number, 'predicted' or {run: NAME}."""
        if isinstance(value, str):
            if value != "predicted" or not allow_predicted:
                allowed = "a number, 'predicted' or {run: NAME}" if allow_predicted else "a number or {run: NAME}"
                self.fail(key, f"must be {allowed}, found {value!r}{_suggest(value, ['predicted'])}")
            if metric not in PREDICTED.get(self.kind, {}):
                have = sorted(PREDICTED.get(self.kind, {})) or "none"
                self.fail(key, f"metric {metric!r} of a {self.kind} scenario has no closed-form prediction; "
                               f"'predicted' exists for {have}")
            return "predicted"
        if isinstance(value, dict):
            if set(value) != {"run"}:
                self.fail(key, f"a run reference is {{run: NAME}}, found {value!r}")
            if value["run"] not in self.run_names:
                self.fail(f"{key}.run", f"no run named {value['run']!r}{_suggest(value['run'], self.run_names)}; "
                                        f"the runs are {self.run_names}")
            return {"run": value["run"]}
        return self.number(value, key)

    def where(self, value, key: str) -> dict:
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.fail(key, f"must be a mapping of run fields to values, found {value!r}")
        fields = sorted({f for r in self.runs for f in r.fields})
        selected = {}
        for name, wanted in value.items():
            if name not in fields:
                self.fail(f"{key}.{name}", f"is not a field of a {self.kind} run{_suggest(name, fields)}; "
                                           f"the fields are {fields}")
            options = wanted if isinstance(wanted, list) else [wanted]
            present = [r.fields[name] for r in self.runs]
            for option in options:
                if option not in present:
                    shown = sorted({str(p) for p in present})
                    self.fail(f"{key}.{name}", f"no run has {name} = {option!r}{_suggest(option, shown)}; "
                                               f"found {shown}")
            selected[name] = options
        return selected

    def bounds(self, value, key: str) -> dict:
        if not isinstance(value, dict) or not value or set(value) - {"min", "max"}:
            self.fail(key, f"must be a mapping with min and/or max, found {value!r}")
        out = {b: self.number(value[b], f"{key}.{b}") for b in ("min", "max") if b in value}
        if "min" in out and "max" in out and out["min"] > out["max"]:
            self.fail(key, f"min = {out['min']!r} is above max = {out['max']!r}")
        return out

    def entry(self, entry, key: str, implied_where: dict) -> list[Expectation]:
        if not isinstance(entry, dict):
            self.fail(key, f"an expectation is a mapping of keys, found {entry!r}")
        for name in entry:
            if name not in ENTRY_KEYS:
                self.fail(f"{key}.{name}", f"is not an expectation key{_suggest(name, ENTRY_KEYS)}; "
                                           f"allowed: {list(ENTRY_KEYS)}")
        metrics = METRICS[self.kind]
        metric = entry.get("metric")
        if metric is not None and (not isinstance(metric, str) or metric not in metrics):
            self.fail(f"{key}.metric", f"{metric!r} is not a metric of a {self.kind} scenario"
                                       f"{_suggest(metric, metrics)}; the metrics are {sorted(metrics)}")
        where = {**implied_where, **self.where(entry.get("where"), f"{key}.where")}
        if not any(_selects(where, r.fields) for r in self.runs):
            self.fail(f"{key}.where", f"{entry.get('where')!r} selects no run")
        rules: list[tuple[str, dict]] = []
        if "min" in entry or "max" in entry:
            rules.append(("bounds", {b: self.reference(entry[b], f"{key}.{b}", False, metric)
                                     for b in ("min", "max") if b in entry}))
        if "near" in entry:
            if ("tol" in entry) == ("rtol" in entry):
                self.fail(f"{key}.near", "needs exactly one of tol (absolute) or rtol (relative)")
            tolerance = "tol" if "tol" in entry else "rtol"
            rules.append(("near", {"near": self.reference(entry["near"], f"{key}.near", True, metric),
                                   tolerance: self.number(entry[tolerance], f"{key}.{tolerance}", positive=True)}))
        elif "tol" in entry or "rtol" in entry:
            self.fail(f"{key}.{'tol' if 'tol' in entry else 'rtol'}", "belongs to near:, which is missing")
        for rule in ("converged", "hosts_agree"):
            if rule in entry:
                rules.append((rule, {"tol": self.number(entry[rule], f"{key}.{rule}", positive=True)}))
        if "hosts_agree" in entry and self.kind not in HOST_KINDS:
            self.fail(f"{key}.hosts_agree", f"other hosts run {list(HOST_KINDS)} scenarios, not {self.kind}")
        if "stable" in entry:
            if not isinstance(entry["stable"], bool):
                self.fail(f"{key}.stable", f"must be true or false, found {entry['stable']!r}")
            if self.kind not in ("step", "system"):
                self.fail(f"{key}.stable", f"applies to step and system runs, not to a {self.kind} scenario")
            rules.append(("stable", {"stable": entry["stable"]}))
        if "spread" in entry:
            rules.append(("spread", self.bounds(entry["spread"], f"{key}.spread")))
        if "spread_ratio" in entry:
            rules.append(("spread_ratio", self.spread_ratio(entry["spread_ratio"], f"{key}.spread_ratio", where)))
        if "monotonic" in entry:
            if entry["monotonic"] not in ("increasing", "decreasing"):
                self.fail(f"{key}.monotonic", f"must be increasing or decreasing, found {entry['monotonic']!r}"
                                              f"{_suggest(entry['monotonic'], ['increasing', 'decreasing'])}")
            along = entry.get("along", "inertia")
            numeric = sorted({f for r in self.runs for f, v in r.fields.items() if isinstance(v, float)})
            if along not in numeric:
                self.fail(f"{key}.along", f"must be a numeric run field {numeric}, found {along!r}")
            rules.append(("monotonic", {"direction": entry["monotonic"], "along": along}))
        elif "along" in entry:
            self.fail(f"{key}.along", "belongs to monotonic:, which is missing")
        if not rules:
            self.fail(key, "states no rule: give min/max, near, converged, hosts_agree, stable, spread, "
                           "spread_ratio or monotonic")
        if metric is None and any(rule not in ("stable", "hosts_agree") for rule, _ in rules):
            self.fail(f"{key}.metric", f"is missing; the metrics of a {self.kind} scenario are {sorted(metrics)}")
        label = entry.get("name")
        if label is not None and not isinstance(label, str):
            self.fail(f"{key}.name", f"must be a string, found {label!r}")
        return [Expectation(self.scenario["name"], self.source, key, label or _describe(rule, metric, params),
                            rule, metric, where, params) for rule, params in rules]

    def spread_ratio(self, value, key: str, where: dict) -> dict:
        if not isinstance(value, dict) or "of" not in value or set(value) - {"of", "min", "max"}:
            self.fail(key, f"must be {{of: [A, B], min/max: number}}, found {value!r}")
        of = value["of"]
        controllers = sorted({r.fields.get("controller") for r in self.runs} - {None})
        if not (isinstance(of, list) and len(of) == 2 and all(c in controllers for c in of)):
            self.fail(f"{key}.of", f"must name two controllers of {controllers}, found {of!r}")
        out = self.bounds({k: v for k, v in value.items() if k != "of"}, key)
        return {"of": list(of), **out}


def _describe(rule: str, metric: str | None, params: dict) -> str:
    def text(bound):
        return f"run {bound['run']}" if isinstance(bound, dict) else f"{bound:g}" if isinstance(bound, float) \
            else str(bound)

    if rule == "bounds":
        return f"{metric} in [{text(params.get('min', '-inf'))}, {text(params.get('max', 'inf'))}]"
    if rule == "near":
        tolerance = f"tol {params['tol']:g}" if "tol" in params else f"rtol {params['rtol']:g}"
        return f"{metric} near {text(params['near'])} ({tolerance})"
    if rule == "hosts_agree":
        return f"response agrees across hosts within {params['tol']:g}"
    if rule == "converged":
        return f"{metric} converged within {params['tol']:g}"
    if rule == "stable":
        return "settles" if params["stable"] else "does not settle"
    if rule == "spread_ratio":
        return f"{metric} spread {params['of'][0]}/{params['of'][1]} ratio"
    if rule == "monotonic":
        return f"{metric} {params['direction']} with {params['along']}"
    return f"{metric} {rule}"


def _selects(where: dict, fields: dict) -> bool:
    return all(fields.get(name) in options for name, options in where.items())


def read_expectations(scenario: dict, source: str) -> list[Expectation]:
    """Every expectation of a loaded scenario (scenario-level `expect:` and, for step scenarios, each case's)."""
    reader = _Reader(scenario, source)
    blocks = [("expect", scenario.get("expect"), {})]
    if scenario["kind"] == "step":
        blocks += [(f"cases[{i}].expect", case.get("expect"), {"case": [case["name"]]})
                   for i, case in enumerate(scenario["cases"]) if isinstance(case, dict)]
    out = []
    for key, block, implied in blocks:
        if block is None:
            continue
        if not isinstance(block, list):
            reader.fail(key, f"must be a list of expectations, found {type(block).__name__}")
        for i, entry in enumerate(block):
            out.extend(reader.entry(entry, f"{key}[{i}]", implied))
    return out


def selects(expectation: Expectation, fields: dict) -> bool:
    """Does the expectation apply to a run with these fields?"""
    return _selects(expectation.where, fields)
