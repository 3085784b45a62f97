"""Expectations against measured runs: one Verdict per expectation, run (or group) and host."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from cosim.checks.execute import HOST_ALGORITHM
from cosim.checks.spec import Expectation, selects

PASS, FAIL, SKIP = "PASS", "FAIL", "SKIP"
AGREE = f"max |q - q_master({HOST_ALGORITHM})|"  # what hosts_agree measures: the master on the hosts' data flow


@dataclass(frozen=True)
class Verdict:
    """value: what was measured (None: nothing to measure); bound: what was allowed, as text; message: why it
    failed or was skipped, with the value and the bound."""

    scenario: str
    source: str
    run: str
    host: str
    name: str
    rule: str
    metric: str | None
    value: float | None
    bound: str
    status: str
    message: str = ""

    @property
    def id(self) -> str:
        host = "" if self.host == "master" else f" [{self.host}]"
        return f"{self.scenario} :: {self.run} :: {self.name}{host}"

    def as_dict(self) -> dict:
        return {**asdict(self), "id": self.id}


def _g(x) -> str:
    return "None" if x is None else f"{x:.6g}"


class _Evaluator:
    def __init__(self, records: dict, hosts: tuple):
        self.records, self.hosts = records, hosts

    def verdict(self, e: Expectation, run: str, host: str, value, bound: str, ok: bool | None, why: str = ""):
        if ok is None:
            status, message = SKIP, why
        elif ok:
            status, message = PASS, ""
        else:
            what = {"stable": "settles", "hosts_agree": AGREE}.get(e.rule, e.metric)
            message = f"{what} = {_g(value)}, allowed {bound}" + (f" ({why})" if why else "")
            status = FAIL
        return Verdict(e.scenario, e.source, run, host, e.name, e.rule, e.metric,
                       None if value is None else float(value), bound, status, message)

    def selected(self, e: Expectation, host: str, variant: str = "base") -> list:
        return [r for r in self.records.get((e.source, variant, host), []) if selects(e, r.fields)]

    def resolve(self, bound, e: Expectation, record, host: str):
        """A bound as a number: itself, the run's prediction, or another run's value of the same metric."""
        if bound == "predicted":
            return record.predicted.get(e.metric)
        if isinstance(bound, dict):
            other = [r for r in self.records.get((e.source, "base", host), []) if r.run == bound["run"]]
            return other[0].metrics.get(e.metric) if other else None
        return bound

    def run_rule(self, e: Expectation) -> list[Verdict]:
        out = []
        hosts = ("master",) if e.rule == "converged" else \
            tuple(h for h in self.hosts if h != "master") if e.rule == "hosts_agree" else self.hosts
        if e.rule == "hosts_agree" and not hosts:
            for record in self.selected(e, "master"):
                out.append(self.verdict(e, record.run, "master", None, f"< {e.params['tol']:g}", None,
                                        "needs another host: check --host all (or ecos, libcosim)"))
            return out
        for host in hosts:
            for record in self.selected(e, host):
                out.append(self.verdict(e, record.run, host, None, "", None, record.skipped) if record.skipped
                           else self.one(e, record, host))
        return out

    def one(self, e: Expectation, record, host: str) -> Verdict:
        value = record.metrics.get(e.metric) if e.metric else None
        p = e.params
        if e.rule == "stable":
            settled = record.metrics.get("settling_time_s") is not None  # within 2 % of the step at the end
            return self.verdict(e, record.run, host, float(settled), f"{int(p['stable'])} (1: settles, 0: does not)",
                                settled == p["stable"])
        if e.rule == "converged":
            half = [r for r in self.selected(e, "master", "halved") if r.run == record.run]
            other = half[0].metrics.get(e.metric) if half else None
            if value is None or other is None:
                return self.verdict(e, record.run, host, None, f"|change| < {p['tol']:g}", False,
                                    f"no value: {_g(value)} at the step, {_g(other)} at half the step")
            change = abs(value - other)
            return self.verdict(e, record.run, host, change, f"|change| < {p['tol']:g}", change < p["tol"],
                                f"{_g(value)} at the step, {_g(other)} at half the step")
        if e.rule == "hosts_agree":
            reference = [r for r in self.records.get((e.source, "base", "reference"), []) if r.run == record.run]
            if not reference or record.trace is None:
                return self.verdict(e, record.run, host, None, f"< {p['tol']:g}", False, "no reference run")
            difference = _trace_difference(reference[0].trace, record.trace)
            return self.verdict(e, record.run, host, difference, f"{AGREE} < {p['tol']:g}",
                                difference < p["tol"])
        if not _finite(value):
            return self.verdict(e, record.run, host, None, "a value", False,
                                "the run gave no value" + ("" if value is None else f" ({value})"))
        itself = [b for b in ("min", "max", "near") if p.get(b) == {"run": record.run}]
        if itself and len(itself) == len([b for b in ("min", "max", "near") if b in p]):
            return self.verdict(e, record.run, host, value, f"run {record.run}", None,
                                "compares the run with itself, which cannot fail: not checked")
        if e.rule == "bounds":  # a side that is this run itself bounds nothing: left open
            low = self.resolve(-math.inf if "min" in itself else p.get("min", -math.inf), e, record, host)
            high = self.resolve(math.inf if "max" in itself else p.get("max", math.inf), e, record, host)
            bound = f"[{_g(low)}, {_g(high)}]"
            given = [x for b, x in (("min", low), ("max", high)) if b in p and b not in itself]
            if not all(map(_finite, given)):  # another run's NaN or infinite value bounds nothing
                return self.verdict(e, record.run, host, value, bound, False, "the bound has no value")
            return self.verdict(e, record.run, host, value, bound, low <= value <= high)
        if e.rule == "near":
            centre = self.resolve(p["near"], e, record, host)
            if not _finite(centre):  # an infinite centre with rtol would allow everything
                return self.verdict(e, record.run, host, value, f"near {p['near']}", False,
                                    "the prediction has no value for this run (no overshoot predicted?)")
            tol = p["tol"] if "tol" in p else p["rtol"] * abs(centre)
            bound = f"{_g(centre)} +- {_g(tol)}"
            return self.verdict(e, record.run, host, value, bound, abs(value - centre) <= tol)
        raise AssertionError(e.rule)

    def group_rule(self, e: Expectation) -> list[Verdict]:
        out = []
        for host in self.hosts:
            records = self.selected(e, host)
            if not records:
                continue
            label = _group_label(e, records)
            skipped = [r.skipped for r in records if r.skipped]
            if skipped:  # the host ran none of the group's runs (one reason: the same FMUs for every run)
                out.append(self.verdict(e, label, host, None, "", None, skipped[0]))
                continue
            values = [r.metrics.get(e.metric) for r in records]
            p = e.params
            if not all(map(_finite, values)):  # a NaN would drop out of max() and min() unseen
                out.append(self.verdict(e, label, host, None, "values for every run", False,
                                        "a run gave no value"))
                continue
            if e.rule == "spread":
                spread = max(values) - min(values)
                bound = f"[{_g(p.get('min', -math.inf))}, {_g(p.get('max', math.inf))}]"
                out.append(self.verdict(e, label, host, spread, bound,
                                        p.get("min", -math.inf) <= spread <= p.get("max", math.inf),
                                        f"spread of {len(values)} runs"))
            elif e.rule == "spread_ratio":
                spreads = []
                for controller in p["of"]:
                    vs = [r.metrics[e.metric] for r in records if r.fields.get("controller") == controller]
                    spreads.append(max(vs) - min(vs) if vs else None)
                ratio = None if None in spreads or spreads[1] == 0 else spreads[0] / spreads[1]
                bound = f"[{_g(p.get('min', -math.inf))}, {_g(p.get('max', math.inf))}]"
                ok = ratio is not None and p.get("min", -math.inf) <= ratio <= p.get("max", math.inf)
                out.append(self.verdict(e, label, host, ratio, bound, ok,
                                        f"spreads {p['of'][0]} {_g(spreads[0])}, {p['of'][1]} {_g(spreads[1])}"))
            elif e.rule == "monotonic":  # one sequence per combination of the other fields (e.g. per case)
                sequences: dict = {}
                for r in records:
                    others = tuple((k, v) for k, v in sorted(r.fields.items()) if k != p["along"])
                    sequences.setdefault(others, []).append(r)
                for others, members in sequences.items():
                    ordered = sorted(members, key=lambda r: r.fields[p["along"]])
                    steps = np.diff([r.metrics[e.metric] for r in ordered])
                    worst = float(steps.min() if p["direction"] == "increasing" else -steps.max()) \
                        if len(steps) else 0.0
                    along = ", ".join(f"{_g(r.metrics[e.metric])}" for r in ordered)
                    name = ", ".join(f"{k}={v}" for k, v in others) or label
                    out.append(self.verdict(e, name, host, worst, f"every step {p['direction'][:-3]}es (> 0)",
                                            len(steps) > 0 and worst > 0, f"along {p['along']}: {along}"))
        return out


def _finite(value) -> bool:
    return value is not None and math.isfinite(value)


def _group_label(e: Expectation, records) -> str:
    if not e.where:
        return "all runs"
    return ", ".join(f"{k}={'|'.join(str(v) for v in vs)}" for k, vs in e.where.items())


def _trace_difference(reference: tuple, other: tuple) -> float:
    """max |other - reference| over the time points both have (matched on the grid index)."""
    (t_ref, q_ref), (t_other, q_other) = reference, other
    h = t_ref[1] - t_ref[0]
    index = {round(t / h): i for i, t in enumerate(t_ref)}
    pairs = [(index[round(t / h)], j) for j, t in enumerate(t_other) if round(t / h) in index]
    if not pairs:
        return math.inf
    i, j = np.array(pairs).T
    return float(np.max(np.abs(np.asarray(q_other)[j] - np.asarray(q_ref)[i])))


def evaluate(expectations: list[Expectation], records: dict, hosts: tuple) -> list[Verdict]:
    """records: {(source, variant, host): [RunRecord]}; hosts: the hosts the user asked for."""
    evaluator = _Evaluator(records, hosts)
    out = []
    for e in expectations:
        out.extend(evaluator.group_rule(e) if e.is_group else evaluator.run_rule(e))
    return out
