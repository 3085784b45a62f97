"""`phd-cosim check` without its printing: find the scenario files, read their expectations (refusing bad files
before anything runs), plan the runs the selected expectations need, run them on the worker processes, and
evaluate."""
from __future__ import annotations

import os

import time
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from cosim.checks.catalog import HOST_KINDS, runs_of
from cosim.checks.evaluate import Verdict, evaluate
from cosim.checks.execute import Job, run_job
from cosim.checks.hosts import HOSTS, HostError
from cosim.checks.spec import Expectation, read_expectations, selects
from cosim.errors import ConfigurationError, ScenarioError, SimulationError
from cosim.experiments.loader import load_scenario
from cosim.formats.file_kinds import other_file_kind
from cosim.formats.ssp import SspError
from cosim.formats.yaml_files import load_yaml_file
from cosim.platform.bounded_read import regular_file_problem
from cosim.platform.globs import check_pattern, glob_matches, is_glob
from cosim.platform.process_pool import run_jobs


@dataclass
class CheckedScenario:
    path: Path
    scenario: dict
    expectations: list
    seconds: float = 0.0
    result: dict | None = None          # the master runner's result (figure data)


@dataclass
class CheckReport:
    scenarios: list
    verdicts: list = field(default_factory=list)
    seconds: float = 0.0
    notes: list = field(default_factory=list)


def scenario_files(paths) -> list[Path]:
    """The .yaml/.yml files named or found (recursively) in the folders named, sorted within each folder;
    a path that does not exist raises FileNotFoundError."""
    return [path for path, _ in _files(paths)]


def _files(paths) -> list[tuple[Path, bool]]:
    """(file, found by searching a folder) for each file named or found, once each."""
    files: dict[Path, bool] = {}
    for p in map(Path, paths):
        if p.is_dir():
            for f in sorted(f for f in p.rglob("*") if f.suffix in (".yaml", ".yml") and f.is_file()):
                files.setdefault(f, True)
        elif regular_file_problem(p) is None:
            files[p] = False
        else:  # missing, or a device, pipe or socket: said which
            raise FileNotFoundError(f"{p}: {regular_file_problem(p)}")
    return list(files.items())


def matcher(pattern: str | None):
    """-k: a case-insensitive substring of the expectation's id, or a glob (with * ? [) of the whole id."""
    if not pattern:
        return lambda text: True
    lowered = check_pattern(pattern, "-k").lower()  # PatternError (a ValueError) for a pattern over the limit
    if is_glob(pattern):
        return lambda text: glob_matches(text.lower(), lowered, "-k")
    return lambda text: lowered in text.lower()


def _ids(e: Expectation, scenario: dict) -> list[str]:
    runs = [r for r in runs_of(scenario) if selects(e, r.fields)]
    if e.is_group:
        from cosim.checks.evaluate import _group_label

        return [f"{e.scenario} :: {_group_label(e, runs)} :: {e.name}"]
    return [f"{e.scenario} :: {r.name} :: {e.name}" for r in runs]


def _shown(path) -> str:
    """`path` as the user would have typed it from here: relative when it lies under the working directory (the
    command line makes every path absolute before FMUs run), else as it is."""
    relative = os.path.relpath(path)
    return path if relative.startswith("..") else relative


def load_checks(paths, pattern: str | None = None, skipped: list | None = None) -> list[CheckedScenario]:
    """Every scenario file with expectations (selected by -k); ScenarioError for the first bad file. In a folder,
    the signals files and system files beside the scenarios are passed over (a line for each goes to `skipped`);
    a file named on its own is always read as a scenario."""
    match = matcher(pattern)
    out = []
    for path, searched in _files(paths):
        if searched:
            kind = other_file_kind(load_yaml_file(path, ScenarioError))
            if kind is not None:
                if skipped is not None:
                    skipped.append(f"{_shown(path)}: skipped, {kind} (not a scenario)")
                continue
        scenario = load_scenario(path)
        if scenario["kind"] == "sweep":  # design maps: no expect: entries (a sweep file refuses the key)
            continue
        expectations = [e for e in read_expectations(scenario, str(path)) if any(map(match, _ids(e, scenario)))]
        if expectations:
            out.append(CheckedScenario(path, scenario, expectations))
    return out


def plan(checked: CheckedScenario, hosts: tuple) -> list[Job]:
    """The jobs one scenario's expectations need."""
    scenario, es, path = checked.scenario, checked.expectations, str(checked.path)
    kind = scenario["kind"]
    runs = runs_of(scenario)

    def needed(rules=None) -> tuple:
        return tuple(r.name for r in runs if any(selects(e, r.fields) for e in es if rules is None or e.rule in rules))

    jobs = [Job(path)]
    converged = needed({"converged"})
    if converged:
        jobs += [Job(path, "halved", "master", (n,)) for n in converged] if kind == "step" else \
            [Job(path, "halved", "master", None if kind != "system" else converged)]
    others = [h for h in hosts if h != "master"]
    if kind in HOST_KINDS and others:
        jobs += [Job(path, "base", host, (n,)) for host in others for n in needed()]
        if needed({"hosts_agree"}):
            jobs += [Job(path, "base", "reference", (n,)) for n in needed({"hosts_agree"})]
    return jobs


class CheckRunError(RuntimeError):
    """A job could not be run: `bad_input` for a bad scenario, SSP, FMU or value, else a failed run; the message
    names the scenario file."""

    def __init__(self, message: str, bad_input: bool):
        super().__init__(message, bad_input)
        self.message, self.bad_input = message, bad_input

    def __str__(self) -> str:
        return self.message


def _timed(job: Job, fmus: dict):
    start = time.perf_counter()
    try:
        records, result = run_job(job, fmus)
    except (ConfigurationError, SspError) as error:
        raise CheckRunError(f"{job.path}: {' '.join(str(error).split())}", True) from None
    except (SimulationError, HostError) as error:
        where = "" if job.host == "master" else f" in {job.host}"
        raise CheckRunError(f"{job.path}: a run failed{where}: {' '.join(str(error).split())}", False) from None
    except (ValueError, OSError) as error:
        raise CheckRunError(f"{job.path}: {' '.join(str(error).split())}", True) from None
    return records, result, time.perf_counter() - start


def run_checks(checked: list[CheckedScenario], fmus: dict, hosts: tuple = ("master",), workers: int = 2,
               pattern: str | None = None) -> CheckReport:
    """Run every job (longest first) and evaluate every expectation."""
    for host in hosts:
        if host not in HOSTS:
            raise ValueError(f"host {host!r} is not known; choose from {list(HOSTS)} or all")
    report = CheckReport(checked)
    start = time.perf_counter()
    jobs = [(i, job) for i, c in enumerate(checked) for job in plan(c, hosts)]
    for c in checked:
        if c.scenario["kind"] not in HOST_KINDS and any(h != "master" for h in hosts):
            report.notes.append(f"{c.path}: a {c.scenario['kind']} scenario runs in the master only "
                                f"(other hosts run {list(HOST_KINDS)} scenarios)")
    jobs.sort(key=lambda ij: ij[1].runs is not None)  # whole scenarios first: they take longest
    records: dict = {}
    outcomes = run_jobs(partial(_timed, fmus=fmus), [job for _, job in jobs], workers)
    for (i, job), (recs, result, seconds) in zip(jobs, outcomes):
        c = checked[i]
        c.seconds += seconds
        if result is not None and job.variant == "base" and job.host == "master":
            c.result = result
        records.setdefault((str(c.path), job.variant, job.host), []).extend(recs)
        for reason in {r.skipped for r in recs if r.skipped} - set(report.notes):  # once each: host, FMU, why
            report.notes.append(reason)
    match = matcher(pattern)
    for c in checked:
        verdicts = evaluate(c.expectations, records, tuple(hosts))
        report.verdicts += [v for v in verdicts if match(f"{v.scenario} :: {v.run} :: {v.name}")]
    report.seconds = time.perf_counter() - start
    return report


def counts(verdicts: list[Verdict]) -> dict:
    return {status: sum(v.status == status for v in verdicts) for status in ("PASS", "FAIL", "SKIP")}
