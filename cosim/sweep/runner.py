"""The worker side of a sweep: runs of one batch, one simulation after another in this process, each turned
into one row (parameters, metrics, status, error text, wall time); a failing run records its error."""
from __future__ import annotations

import hashlib
import math
import os
import pickle
import time
from collections import OrderedDict
from dataclasses import replace
from pathlib import Path

import numpy as np

from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.compiled_loop import expect_work
from cosim.master.prepared_run import PreparedSystem
from cosim.master.signals import Step
from cosim.platform.tool_files import new_temporary_folder
from cosim.sweep.expressions import evaluate, parse_expression
from cosim.sweep.metrics import compute_metrics
from cosim.sweep.plan import SweepPlan

_FILES: dict[str, str] = {}  # fmu key -> local file, once per worker process
_FOLDER: str | None = None  # where this process writes the FMUs it received as bytes


def local_fmu(key: str, source) -> str:
    """A local path of the FMU `key`: `source` is its path (same machine) or its bytes (written once per process
    into this process's private temporary folder, named by the hash, so the master extracts it once per process
    too; a shared folder under /tmp would let another user plant a binary there first)."""
    if key in _FILES and os.path.isfile(_FILES[key]):  # a path given by an earlier sweep may be gone since
        return _FILES[key]
    if isinstance(source, (str, os.PathLike)):
        _FILES[key] = str(source)
        return _FILES[key]
    global _FOLDER
    if _FOLDER is None or not os.path.isdir(_FOLDER):
        _FOLDER = new_temporary_folder("sweep")  # private (mkdtemp), this process's, removed at its exit
    path = Path(_FOLDER) / f"{key}.fmu"
    path.write_bytes(source)
    _FILES[key] = str(path)
    return _FILES[key]


def run_values(plan: SweepPlan, values: dict) -> tuple[dict, float, float]:
    """({component: start values}, target, step time) of one run with parameter `values`."""
    starts = {c.name: dict(c.start_values) for c in plan.system.components}
    target, step_time = plan.target, plan.step_time
    if "controller" in values:
        starts.setdefault("ctrl", {}).update(plan.presets[str(values["controller"])])
    for name, value in values.items():
        if name == "step.target":
            target = float(value)
        elif name == "step.time":
            step_time = float(value)
        elif name != "controller":
            component, _, variable = name.partition(".")
            starts.setdefault(component, {})[variable] = value
    return starts, target, step_time


# metrics that exist for every run: NaN in them is not "does not exist" (as for a settling time) but a non-number
ALWAYS_DEFINED = ("stable", "max_abs_torque", "energy_J", "final_error")


def not_finite(row: dict, metrics, expressions: dict) -> list[str]:
    """What in a run's row is not a number: an expression that is NaN or infinite, a metric that is infinite or
    NaN where it always exists (ALWAYS_DEFINED; a step metric's NaN says it does not exist, e.g. no settling).
    Each such value becomes NaN in `row`, as a failed run's metrics are; the list says which, in order."""
    found = []
    for name in metrics:
        if math.isinf(row[name]) or (math.isnan(row[name]) and name in ALWAYS_DEFINED):
            found.append(f"metric {name} = {row[name]}, not a finite number (the run diverged?)")
            row[name] = math.nan
    for name, text in expressions.items():
        if not math.isfinite(row[name]):
            found.append(f"expression {name} = {row[name]} ({text}), not a finite number")
            row[name] = math.nan
    return found


def run_config(plan: SweepPlan) -> SimulationConfig:
    return SimulationConfig(stop_time=plan.stop_time, step=plan.step, algorithm=plan.algorithm, progress=False)


MAX_PREPARED = 8  # prepared systems a process keeps (one per plan and step shape); the oldest are closed first
_PREPARED: "OrderedDict[tuple, PreparedSystem]" = OrderedDict()


def close_prepared() -> int:
    """Close every prepared system this process keeps (their instances freed); returns how many there were."""
    count = len(_PREPARED)
    while _PREPARED:
        _PREPARED.popitem(last=False)[1].close()
    return count


class PreparedRuns:
    """The prepared systems of one plan in this process (cosim.master.prepared_run), one per set of driven inputs (a
    step at t = 0 is a start value, not a signal), made on first use and kept for later batches of the plan."""

    def __init__(self, plan: SweepPlan, files: dict):
        self.plan, self.files = plan, files
        where = [(key, str(source) if isinstance(source, (str, os.PathLike)) else "bytes")
                 for key, source in sorted(files.items())]  # an FMU's path, or its bytes written by local_fmu
        self.key = hashlib.sha256(pickle.dumps((plan, where))).hexdigest()
        self._checked: set = set()  # keys whose files were found in this batch (one stat per file a batch)

    def system(self, signal_inputs: tuple) -> PreparedSystem:
        key = (self.key, signal_inputs)
        prepared = _PREPARED.get(key)
        if prepared is not None and key not in self._checked:
            if all(os.path.isfile(c.fmu) for c in prepared.system.components):
                self._checked.add(key)
            else:
                _PREPARED.pop(key).close()  # a file it was prepared from is gone (an earlier sweep's folder)
                prepared = None
        if prepared is None:
            plan = self.plan
            components = tuple(replace(c, fmu=Path(local_fmu(str(c.fmu), self.files[str(c.fmu)])))
                               for c in plan.system.components)
            signals = {name: plan.system.signals.get(name) for name in signal_inputs}
            system = replace(plan.system, components=components, signals=signals)
            prepared = _PREPARED[key] = PreparedSystem(system, run_config(plan))
            self._checked.add(key)
            while len(_PREPARED) > MAX_PREPARED:
                _PREPARED.popitem(last=False)[1].close()
        _PREPARED.move_to_end(key)
        return prepared


def run_one(plan: SweepPlan, files: dict, values: dict, prepared: PreparedRuns | None = None) -> dict:
    """One run's metrics and status: {metric: float, 'status': 'ok' | 'failed', 'error': text}; an expression whose
    value is NaN or infinite, or a metric that is infinite (or NaN where it always exists: ALWAYS_DEFINED), fails
    the run (that value NaN, the error naming it; the other metrics kept). With `prepared`, the run reuses that
    plan's prepared system (instances reset, coupling and loop kept: the same rows bit for bit); without, it runs
    a fresh simulate()."""
    starts, target, step_time = run_values(plan, values)
    component, _, variable = plan.step_input.partition(".")
    signals = dict(plan.system.signals)
    if step_time == 0.0:
        starts.setdefault(component, {})[variable] = target  # a step at t = 0 is the input's start value
    else:
        signals[plan.step_input] = Step(step_time, after=target)
    if prepared is None:
        components = tuple(replace(c, fmu=Path(local_fmu(str(c.fmu), files[str(c.fmu)])),
                                   start_values=starts[c.name]) for c in plan.system.components)
        system = replace(plan.system, components=components, signals=signals)

        def execute(keep):
            simulate(system, run_config(plan), keep=keep)
    else:
        def execute(keep):
            prepared.system(tuple(signals)).run(start_values=starts, signals=signals, keep=keep)
    names = list(plan.metrics) + list(plan.expressions)
    kept, nonfinite = {}, []

    def keep(record, error) -> None:  # the row exists before the instances end (their end may crash or hang)
        if error is None:
            row = compute_metrics(record, plan.metrics, plan.observe, target, step_time, plan.settle)
            for name, text in plan.expressions.items():
                row[name] = evaluate(parse_expression(text), record)
            nonfinite.extend(not_finite(row, plan.metrics, plan.expressions))
            kept.update(row)

    try:
        execute(keep)
        if nonfinite:
            return {**kept, "status": "failed", "error": " ".join("; ".join(nonfinite).split())}
        return {**kept, "status": "ok", "error": ""}
    except Exception as error:  # noqa: BLE001 - a failing run is a row, the sweep goes on
        if "KeyboardInterrupt" in str(error):  # Ctrl-C landed in a pythonfmu FMU: not the run's failure
            raise KeyboardInterrupt from None
        row = {name: math.nan for name in names}
        if isinstance(error, PartialResultError) and "stable" in row:
            row["stable"] = 0.0  # diverged until an FMU refused a non-finite value: not stable
        return {**row, "status": "failed", "error": " ".join(f"{type(error).__name__}: {error}".split())}


def run_batch(plan: SweepPlan, files: dict, first: int, columns: dict, should_stop=None) -> dict:
    """Runs first, first + 1, ... with columns {parameter: values of these runs}; returns the batch as columns:
    {'index': ..., parameters..., metrics..., 'status', 'error', 'wall_time_s'}. should_stop() is asked after
    every run: when true the batch ends early with the runs done so far. A run stopped by SIGINT/SIGTERM
    (cosim.platform.interrupts.Interrupted) is not a row: the batch ends with the runs before it (None if there are none)."""
    from cosim.platform.interrupts import Interrupted

    count = len(next(iter(columns.values()))) if columns else 1
    expect_work(count * round(plan.stop_time / plan.step) * len(plan.system.components))  # loop='auto': compiled
    prepared = PreparedRuns(plan, files) if prepared_enabled() else None
    rows = []
    for i in range(count):
        if rows and should_stop and should_stop():
            break
        values = {name: _plain(column[i]) for name, column in columns.items()}
        start = time.perf_counter()
        try:
            row = run_one(plan, files, values, prepared)
        except Interrupted:
            break
        rows.append({**row, "wall_time_s": time.perf_counter() - start})
    if not rows:
        return None
    count = len(rows)
    batch = {"index": np.arange(first, first + count, dtype=np.int64)}
    batch.update({name: np.asarray(column[:count]) for name, column in columns.items()})
    for key in rows[0]:
        batch[key] = np.array([r[key] for r in rows], dtype=object if key in ("status", "error") else float)
    return batch


PREPARED_ENV = "PHD_COSIM_PREPARED_RUNS"


def prepared_enabled() -> bool:
    """Whether batches reuse prepared systems: PHD_COSIM_PREPARED_RUNS unset or 1; 0 runs every run through a fresh
    simulate() (the old path, for comparison); ValueError names the variable for anything else."""
    value = os.environ.get(PREPARED_ENV, "1").strip()
    if value not in ("0", "1"):
        raise ValueError(f"environment variable {PREPARED_ENV} = {value!r} is not allowed; use 1 or 0")
    return value == "1"


def _plain(value):
    return str(value) if isinstance(value, np.str_) else float(value)
