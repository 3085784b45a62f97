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
                                     # master's on their data flow, jacobi-exchange-after-step
                                     # (max |q_host - q_master|; needs no metric)
      stable: true                   # step/system runs: the response settles (or, with false, does not)
      spread: {max: 1.5}             # group: max - min of the metric over the selected runs
      spread_ratio: {of: [PHD, PD], max: 0.5}   # group: spread of the first controller's runs / the second's
      monotonic: increasing          # group: strictly, along `along:` (default: inertia)
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Optional

from pydantic import Field, PlainValidator, TypeAdapter, model_validator

from cosim.errors import ScenarioError
from cosim.checks.catalog import HOST_KINDS, METRICS, PREDICTED, metric_range, runs_of
from cosim.checks.vacuous import problem
from cosim.formats.schema_errors import HOUSE, Wording, validated
from cosim.formats.schema_types import Flag, Number, Schema, Text, finite, one_of, refused, wrong
from cosim.platform.did_you_mean import did_you_mean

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


def _suggest(word, allowed) -> str:
    return did_you_mean(word, allowed, n=1, parenthesized=True)


EXPECT_WORDING = Wording(value=HOUSE.value, unknown=lambda parent, key, allowed: (
    f"{parent + '.' if parent else ''}{key}: is not an expectation key{_suggest(key, allowed)}; allowed: "
    f"{list(allowed)}"))


def _run_reference(value) -> bool:
    return isinstance(value, dict) and set(value) == {"run"}


def _bound(value):
    """min/max: a number or {run: NAME} (that run's same metric)."""
    if isinstance(value, dict):
        if not _run_reference(value):
            raise refused(f"a run reference is {{run: NAME}}, found {value!r}")
        return value
    if not finite(value):
        raise wrong("a number or {run: NAME}", value)
    return value


def _near(value):
    """near: a number, 'predicted' (the paper's closed form) or {run: NAME}."""
    if isinstance(value, str) and value != "predicted":
        raise refused(f"must be a number, 'predicted' or {{run: NAME}}, found {value!r}"
                      f"{_suggest(value, ['predicted'])}")
    if isinstance(value, str) or isinstance(value, dict):
        return _bound(value) if isinstance(value, dict) else value
    if not finite(value):
        raise wrong("a number, 'predicted' or {run: NAME}", value)
    return value


Bound = Annotated[object, PlainValidator(_bound)]
Positive = Annotated[Number, Field(gt=0)]


class Bounds(Schema):
    """min and/or max, inclusive."""

    MAPPING = "a mapping with min and/or max"
    min: Number = None
    max: Number = None

    @model_validator(mode="after")
    def _ordered(self):
        if not {"min", "max"} & self.model_fields_set:
            raise refused(f"must be a mapping with min and/or max, found {self.model_dump(exclude_unset=True)!r}")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise refused(f"min = {self.min!r} is above max = {self.max!r}")
        return self


class SpreadRatio(Bounds):
    """The spread of the first controller's runs over the second's, bounded."""

    MAPPING = "{of: [A, B], min/max: number}"
    of: Annotated[list[Text], Field(min_length=2, max_length=2)]


class Entry(Schema):
    """One `expect:` entry: one metric, the runs `where` selects, one or more rules (see the module)."""

    MAPPING = "an expectation: a mapping of keys"
    name: Text = None
    where: Optional[dict[str, object]] = None
    metric: Text = None
    min: Bound = None
    max: Bound = None
    near: Annotated[object, PlainValidator(_near)] = None
    tol: Positive = None
    rtol: Positive = None
    converged: Positive = None
    hosts_agree: Positive = None
    stable: Flag = None
    spread: Bounds = None
    spread_ratio: SpreadRatio = None
    monotonic: one_of(("increasing", "decreasing"), "increasing or decreasing") = None
    along: Text = None

    @model_validator(mode="after")
    def _rules_fit_together(self):
        given = self.model_fields_set
        if "near" in given and ("tol" in given) == ("rtol" in given):
            raise refused("needs exactly one of tol (absolute) or rtol (relative)", key="near")
        if "near" not in given and given & {"tol", "rtol"}:
            raise refused("belongs to near:, which is missing", key="tol" if "tol" in given else "rtol")
        if "along" in given and "monotonic" not in given:
            raise refused("belongs to monotonic:, which is missing", key="along")
        return self


BLOCK = TypeAdapter(Optional[list[Entry]])


class _Reader:
    """The checks of an entry against its scenario's runs (metrics of the kind, run fields and names)."""

    def __init__(self, scenario: dict, source: str):
        self.scenario, self.source, self.kind = scenario, source, scenario["kind"]
        self.runs = runs_of(scenario)
        self.run_names = [r.name for r in self.runs]
        twice = sorted({n for n in self.run_names if self.run_names.count(n) > 1})
        if twice:   # two runs with one name are one run made twice: a spread over them is always 0
            how = " (a step run is named case/controller/inertia, the inertia to 6 digits)" \
                if self.kind == "step" else ""
            self.fail(_listing_key(scenario), f"makes the run {twice[0]!r} twice{how}; give each run its own name")

    def fail(self, key: str, message: str):
        raise ExpectationError(f"{self.source}: {key}: {message}")

    def reference(self, value, key: str, metric: str):
        """A bound: a number, 'predicted' or {run: NAME}."""
        if value == "predicted":
            if metric not in PREDICTED.get(self.kind, {}):
                have = sorted(PREDICTED.get(self.kind, {})) or "none"
                self.fail(key, f"metric {metric!r} of a {self.kind} scenario has no closed-form prediction; "
                               f"'predicted' exists for {have}")
            return "predicted"
        if isinstance(value, dict):
            if value["run"] not in self.run_names:
                self.fail(f"{key}.run", f"no run named {value['run']!r}{_suggest(value['run'], self.run_names)}; "
                                        f"the runs are {self.run_names}")
            return {"run": value["run"]}
        return float(value)

    def where(self, value, key: str) -> dict:
        fields = sorted({f for r in self.runs for f in r.fields})
        selected = {}
        for name, wanted in (value or {}).items():
            if name not in fields:
                self.fail(f"{key}.{name}", f"is not a field of a {self.kind} run{_suggest(name, fields)}; "
                                           f"the fields are {fields}")
            options = wanted if isinstance(wanted, list) else [wanted]
            present = [r.fields[name] for r in self.runs]
            for option in options:
                if not _in(option, present):
                    shown = sorted({str(p) for p in present})
                    self.fail(f"{key}.{name}", f"no run has {name} = {option!r}{_suggest(option, shown)}; "
                                               f"found {shown}")
            selected[name] = options
        return selected

    @staticmethod
    def bounds(value: Bounds) -> dict:
        return {b: float(getattr(value, b)) for b in ("min", "max") if getattr(value, b) is not None}

    def entry(self, entry: Entry, key: str, implied_where: dict) -> list[Expectation]:
        given = entry.model_fields_set
        metrics = METRICS[self.kind]
        metric = entry.metric
        if metric is not None and metric not in metrics:
            self.fail(f"{key}.metric", f"{metric!r} is not a metric of a {self.kind} scenario"
                                       f"{_suggest(metric, metrics)}; the metrics are {sorted(metrics)}")
        where = {**implied_where, **self.where(entry.where, f"{key}.where")}
        if not any(_selects(where, r.fields) for r in self.runs):
            self.fail(f"{key}.where", f"{entry.where!r} selects no run")
        rules: list[tuple[str, dict]] = []
        if given & {"min", "max"}:
            for b in ("min", "max"):
                if getattr(entry, b) == "predicted":
                    self.fail(f"{key}.{b}", "must be a number or {run: NAME}, found 'predicted'")
            rules.append(("bounds", {b: self.reference(getattr(entry, b), f"{key}.{b}", metric)
                                     for b in ("min", "max") if b in given}))
        if "near" in given:
            tolerance = "tol" if "tol" in given else "rtol"
            rules.append(("near", {"near": self.reference(entry.near, f"{key}.near", metric),
                                   tolerance: float(getattr(entry, tolerance))}))
        for rule in ("converged", "hosts_agree"):
            if rule in given:
                rules.append((rule, {"tol": float(getattr(entry, rule))}))
        if "hosts_agree" in given and self.kind not in HOST_KINDS:
            self.fail(f"{key}.hosts_agree", f"other hosts run {list(HOST_KINDS)} scenarios, not {self.kind}")
        if "stable" in given:
            if self.kind not in ("step", "system"):
                self.fail(f"{key}.stable", f"applies to step and system runs, not to a {self.kind} scenario")
            rules.append(("stable", {"stable": entry.stable}))
        if "spread" in given:
            rules.append(("spread", self.bounds(entry.spread)))
        if "spread_ratio" in given:
            controllers = sorted({r.fields.get("controller") for r in self.runs} - {None})
            of = entry.spread_ratio.of
            if not all(c in controllers for c in of):
                self.fail(f"{key}.spread_ratio.of", f"must name two controllers of {controllers}, found {of!r}")
            rules.append(("spread_ratio", {"of": list(of), **self.bounds(entry.spread_ratio)}))
        if "monotonic" in given:
            along = entry.along or "inertia"
            numeric = sorted({f for r in self.runs for f, v in r.fields.items() if isinstance(v, float)})
            if along not in numeric:
                self.fail(f"{key}.along", f"must be a numeric run field {numeric}, found {along!r}")
            rules.append(("monotonic", {"direction": entry.monotonic, "along": along}))
        if not rules:
            self.fail(key, "states no rule: give min/max, near, converged, hosts_agree, stable, spread, "
                           "spread_ratio or monotonic")
        if metric is None and any(rule not in ("stable", "hosts_agree") for rule, _ in rules):
            self.fail(f"{key}.metric", f"is missing; the metrics of a {self.kind} scenario are {sorted(metrics)}")
        selected = [r for r in self.runs if _selects(where, r.fields)]
        for rule, params in rules:
            found = problem(rule, metric, params, key, selected, metric_range(metric, self.scenario))
            if found:
                self.fail(found[0], f"{_shown(found[1])} {found[2]}")
        return [Expectation(self.scenario["name"], self.source, key, entry.name or _describe(rule, metric, params),
                            rule, metric, where, params) for rule, params in rules]


def _listing_key(scenario: dict) -> str:
    """The scenario key that lists the runs of its kind (for step: cases when two share a name, else inertias)."""
    kind = scenario["kind"]
    if kind == "step":
        names = [c.get("name") for c in scenario["cases"] if isinstance(c, dict)]
        return "cases" if len(set(names)) < len(names) else "inertias"
    return {"stability": "controllers", "hysteresis": "settings"}.get(kind, "kind")


def _shown(value) -> str:
    return f"{value:g}" if isinstance(value, float) else repr(value)


def _in(option, present: list) -> bool:
    """`option` equals a run's field (a list or mapping where a value belongs equals none)."""
    return any(type(option) is type(p) or (finite(option) and finite(p)) for p in present if option == p)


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
        if block is not None and not isinstance(block, list):
            reader.fail(key, f"must be a list of expectations, found {type(block).__name__}")
        for i, entry in enumerate(validated(BLOCK, block, source, ExpectationError, EXPECT_WORDING, at=key) or ()):
            out.extend(reader.entry(entry, f"{key}[{i}]", implied))
    return out


def selects(expectation: Expectation, fields: dict) -> bool:
    """Does the expectation apply to a run with these fields?"""
    return _selects(expectation.where, fields)
