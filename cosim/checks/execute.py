"""Run what a scenario's expectations need and measure every run: the scenario itself in the master (its own
runner, so the figures come from the same runs), again with the step halved for `converged:`, and in other hosts
for `--host` / `hosts_agree:`. Each job is picklable and runs in a worker process."""
from __future__ import annotations

import copy
import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cosim.checks.catalog import Run, runs_of
from cosim.checks.host_support import HostCannotRun
from cosim.checks.hosts import run_in_host

RESPONSE = "plant.q"


@dataclass
class RunRecord:
    """The measurements of one run in one host: metrics [units of catalog.METRICS], their closed-form
    predictions where the paper has one, and the response trace (time [s], values) for host comparisons."""

    run: str
    fields: dict
    host: str
    metrics: dict
    predicted: dict = field(default_factory=dict)
    trace: tuple | None = None
    skipped: str = ""  # why the host did not run it (one line naming the host and the FMU); then no metrics


@dataclass(frozen=True)
class Job:
    """path: the scenario file; variant 'base' or 'halved' (every step size / sampling interval halved); host as in
    hosts.HOSTS, or 'reference' (the master with HOST_ALGORITHM, the data flow of ecos and libcosim, what they are
    compared with); runs:
    the run names to make (None: the whole scenario through its own runner)."""

    path: str
    variant: str = "base"
    host: str = "master"
    runs: tuple | None = None


def halved(scenario: dict) -> dict:
    """The scenario with its step sizes halved and its samples per period doubled."""
    s = copy.deepcopy(scenario)
    if "simulation" in s:
        s["simulation"]["step"] /= 2.0
    if s["kind"] == "frequency":
        s["position_input"]["samples_per_period"] *= 2
        s["torque_input"]["step"] /= 2.0
        s["torque_input"]["nperseg"] *= 2  # the same frequency resolution
    if s["kind"] == "hysteresis":
        s["samples_per_period"] *= 2
    return s


def run_job(job: Job, fmus: dict) -> tuple[list[RunRecord], dict | None]:
    """The records of the job's runs, and the runner's result (figure data) for a whole-scenario job."""
    from cosim.experiments.loader import load_scenario

    scenario = load_scenario(job.path)
    if job.variant == "halved":
        scenario = halved(scenario)
    if fmus.get("sample_at_step") and scenario["kind"] == "step":  # the clocked controller samples at every step
        scenario["controller"] = {**scenario.get("controller", {}), "sample_period": scenario["simulation"]["step"]}
    wanted = [r for r in runs_of(scenario) if job.runs is None or r.name in job.runs]
    if scenario["kind"] == "system":
        return [_system_record(scenario, fmus, wanted[0], job.host)], None
    if job.runs is not None and scenario["kind"] == "step":
        return [_step_record(scenario, fmus, run, job.host) for run in wanted], None
    from cosim.experiments.run import RUNNERS

    result = RUNNERS[scenario["kind"]](scenario, fmus)
    result["source"] = scenario["source"]
    records = records_from_result(scenario, result)
    return [r for r in records if r.run in {w.name for w in wanted}], result


HOST_ALGORITHM = "jacobi-exchange-after-step"  # ecos's and libcosim's fixed-step data flow, bit for bit


def _algorithm(scenario: dict, host: str) -> str:
    return HOST_ALGORITHM if host == "reference" else scenario["simulation"].get("algorithm", "gauss-seidel")


def _step_record(scenario: dict, fmus: dict, run: Run, host: str) -> RunRecord:
    from cosim.experiments.step import (controllers, predicted_damped_frequency, predicted_overshoot,
                                        response_metrics, step_system)

    case = next(c for c in scenario["cases"] if c["name"] == run.fields["case"])
    params = controllers(case, scenario["nominal_inertia"])[run.fields["controller"]]
    inertia = run.fields["inertia"]
    system = step_system(fmus, scenario, params, inertia)
    sim = scenario["simulation"]
    try:
        time, values = run_in_host("master" if host == "reference" else host, system, sim["stop_time"],
                                   sim["step"], (RESPONSE, "ctrl.tau"), _algorithm(scenario, host))
    except HostCannotRun as why:
        return RunRecord(run.name, run.fields, host, {}, skipped=str(why))
    metrics = response_metrics(time, values[RESPONSE], values["ctrl.tau"], scenario["target"])
    predicted = {"overshoot_pct": predicted_overshoot(run.fields["controller"], params, inertia),
                 "damped_frequency": predicted_damped_frequency(run.fields["controller"], params, inertia)}
    return RunRecord(run.name, run.fields, host, metrics, predicted, (time, values[RESPONSE]))


def records_from_result(scenario: dict, result: dict) -> list[RunRecord]:
    """Per-run records from a scenario runner's result (the master, the scenario's own algorithm)."""
    runs = runs_of(scenario)
    kind = scenario["kind"]
    if kind == "step":
        traces = {(t["case"], t["controller"], t["inertia"]): (t["time"], t["q"]) for t in result["traces"]}
        out = []
        for run, row in zip(runs, result["step"]):
            metrics = {k: row.get(k) for k in ("overshoot_pct", "peak_time_s", "settling_time_s", "damped_frequency",
                                               "final_error", "max_torque", "energy_J")}
            predicted = {"overshoot_pct": row["predicted_overshoot_pct"],
                         "damped_frequency": row.get("predicted_damped_frequency")}
            key = (row["case"], row["controller"], row["inertia"])
            out.append(RunRecord(run.name, run.fields, "master", metrics, predicted, traces.get(key)))
        return out
    if kind == "stability":
        return [RunRecord(run.name, run.fields, "master",
                          {m: result["stability"][run.name][m]["boundary"]
                           for m in ("lowest_bandwidth_hz", "largest_delay_s")}) for run in runs]
    if kind == "frequency":
        return [RunRecord(run.name, run.fields, "master", frequency_metrics(result, run.name, scenario))
                for run in runs]
    if kind == "hysteresis":
        a = scenario["amplitude"]
        out = []
        for run, summary in zip(runs, result["hysteresis"]):
            predicted = 2.0 * summary["k"] * summary["beta"] * a * a + 4.0 * summary.get("nu", 0.0) * a
            out.append(RunRecord(run.name, run.fields, "master", {"dissipated_energy_J":
                                                                  summary["dissipated_energy_J"]},
                                 {"dissipated_energy_J": predicted}))
        return out
    raise ValueError(f"no records for scenario kind {kind!r}")


def frequency_metrics(result: dict, name: str, scenario: dict) -> dict:
    """Errors of the measured impedance against eq. (24) over the points of one input, and its coherence."""
    from cosim.analysis import complex_stiffness_impedance

    points = result["frequency"][name]
    params = scenario["controller"]
    w = np.array([p["omega"] for p in points])
    z = np.array([complex(p["re"], p["im"]) for p in points])
    model = complex_stiffness_impedance(w, params["k"], params["beta"], scenario["inertia"])
    relative = np.abs(z - model) / np.abs(model)
    coherence = [p["coherence"] for p in points if "coherence" in p]
    phase = np.degrees(np.abs(np.angle(z / model)))
    return {"max_relative_error": float(relative.max()), "median_relative_error": float(np.median(relative)),
            "max_magnitude_error_pct": float(100.0 * np.max(np.abs(np.abs(z) / np.abs(model) - 1.0))),
            "max_phase_error_deg": float(phase.max()),
            "median_coherence": float(np.median(coherence)) if coherence else None,
            "min_coherence": float(np.min(coherence)) if coherence else None}


def system_of(scenario: dict, fmu_dir: str):
    """The scenario's SSP as a System, with its `set:` start values, `signals:` and the response recorded."""
    from cosim.master.signals import signal_from_dict
    from cosim.formats.ssp import read_ssp

    base = Path(scenario["source"]).parent
    ssp = Path(scenario["ssp"])
    system = read_ssp(ssp if ssp.is_absolute() else base / ssp, fmu_dir)
    sets: dict = {}
    for name, value in scenario.get("set", {}).items():
        component, _, variable = name.partition(".")
        sets.setdefault(component, {})[variable] = value
    components = tuple(replace(c, start_values={**c.start_values, **sets.get(c.name, {})})
                       for c in system.components)
    response = scenario["response"]
    record = tuple(v for v in (response["variable"], response.get("torque")) if v)
    signals = {name: signal_from_dict(spec, base) for name, spec in scenario.get("signals", {}).items()}
    return replace(system, components=components, record=record, signals=signals)


def _system_record(scenario: dict, fmus: dict, run: Run, host: str) -> RunRecord:
    from cosim.experiments.step import response_metrics

    response, sim = scenario["response"], scenario["simulation"]
    with tempfile.TemporaryDirectory(prefix="phd_cosim_check_") as fmu_dir:
        system = system_of(scenario, fmu_dir)
        variables = system.record
        try:
            time, values = run_in_host("master" if host == "reference" else host, system, sim["stop_time"],
                                       sim["step"], variables, _algorithm(scenario, host), fmus.get("signal_source"))
        except HostCannotRun as why:
            return RunRecord(run.name, run.fields, host, {}, skipped=str(why))
    q = values[response["variable"]]
    tau = values[response["torque"]] if response.get("torque") else np.full_like(q, math.nan)
    metrics = response_metrics(time, q, tau, response["target"])
    if not response.get("torque"):
        metrics.update(max_torque=None, energy_J=None)
    return RunRecord(run.name, run.fields, host, metrics, {}, (time, q))
