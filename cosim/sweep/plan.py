"""What every worker needs to run any run of a sweep, as picklable data: the base system with its FMUs named by
content hash (workers on other machines get the bytes, not a path), the simulation settings and the metrics."""
from __future__ import annotations

import hashlib
import shutil
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cosim.master.fmi.variable_types import array_problem, scalar_names
from cosim.fmus.choose import loop_fmus
from cosim.platform.did_you_mean import did_you_mean
from cosim.master.system import System
from cosim.master.table_bound import bounded_table
from cosim.sweep.expressions import parse_expression, variables
from cosim.sweep.metrics import recorded_for
from cosim.sweep.parameters import parameter_columns
from cosim.sweep.value_checks import SPECIAL, check_values, column_values
from cosim.sweep.spec import OBSERVE_DEFAULTS, STANDARD_LOOP, settle_of

STEP_INPUT = "ctrl.q_des"


@dataclass(frozen=True)
class SweepPlan:
    """system: components' `fmu` are content hashes (keys of the FMU files); start values in `presets[name]` are
    applied to component `ctrl` when parameter `controller` selects them. Times in seconds."""

    name: str
    system: System
    stop_time: float
    step: float
    algorithm: str
    step_input: str
    target: float
    step_time: float
    metrics: tuple
    expressions: dict
    observe: dict
    settle: dict
    presets: dict = field(default_factory=dict)
    parameter_names: tuple = ()


def fmu_key(path) -> str:
    """Content hash of an FMU file: the name workers cache it under."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:32]


def base_system(spec: dict, fmu_dir: Path, fmus: dict | None = None, reuse: bool = False) -> System:
    """The standard loop (of `fmus` {'controller', 'plant'} if given, else of loop_fmus(spec's `fmus`, default
    auto)) or the SSP named by `system` (relative to the sweep file), with the signals file beside the SSP if
    there is one."""
    if spec["system"] == STANDARD_LOOP:
        from cosim.fmus.standard_loop import standard_closed_loop

        chosen = fmus or loop_fmus(spec.get("fmus", "auto"), fmu_dir, None, reuse)
        return standard_closed_loop(chosen["controller"], chosen["plant"])
    from cosim.formats.signals_file import read_signals_file, signals_file_for
    from cosim.formats.ssp import read_ssp

    path = Path(spec["source"]).parent / spec["system"]
    system = read_ssp(path, fmu_dir)
    if signals_file_for(path).is_file():
        signals, record = read_signals_file(signals_file_for(path))
        system = replace(system, signals=signals, record=record or system.record)
    return system


def make_plan(spec: dict, fmu_dir, fmus: dict | None = None, reuse: bool = False) -> tuple[SweepPlan, dict, dict]:
    """(plan, {fmu key: local path}, parameter columns) of a checked sweep spec. The FMUs are built or extracted
    into a temporary folder and moved into `fmu_dir` only once every name and value of the file is known good, so a
    refused file creates nothing under the output folder (with `reuse`, FMUs already in fmu_dir are taken)."""
    fmu_dir = Path(fmu_dir)
    if reuse and fmu_dir.is_dir():
        return _make_plan(spec, fmu_dir, fmus, reuse)
    from cosim.platform.tool_files import temporary_folder

    with temporary_folder("sweepfmus") as staging:
        plan, files, columns = _make_plan(spec, Path(staging), fmus, reuse)
        moved = {}
        for key, path in files.items():
            try:
                relative = Path(path).resolve().relative_to(Path(staging).resolve())
            except ValueError:  # an FMU given by the caller, outside the staging folder
                moved[key] = path
                continue
            target = fmu_dir / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(path), str(target))
            moved[key] = str(target)
    return plan, moved, columns


def _make_plan(spec: dict, fmu_dir: Path, fmus: dict | None, reuse: bool) -> tuple[SweepPlan, dict, dict]:
    system = base_system(spec, fmu_dir, fmus, reuse)
    fixed = spec.get("start_values", {})
    known = {c.name for c in system.components}
    for name in fixed:
        if name not in known:
            raise ValueError(f"{spec['source']}: start_values.{name}: no component {name!r}; the system has "
                             f"{sorted(known)}{did_you_mean(name, known)}")
    files = {fmu_key(c.fmu): str(c.fmu) for c in system.components}
    components = tuple(replace(c, fmu=Path(fmu_key(c.fmu)), start_values={**c.start_values, **fixed.get(c.name, {})})
                       for c in system.components)
    observe = {**OBSERVE_DEFAULTS, **spec.get("observe", {})}
    expressions = {name: text for name, text in spec.get("expressions", {}).items()}
    record = recorded_for(spec["metrics"], observe)
    for text in expressions.values():
        record |= variables(parse_expression(text))
    step = spec.get("step", {})
    sim = spec["simulation"]
    columns = parameter_columns(spec["parameters"])
    for key, name, _, _ in column_values(spec["parameters"]):
        component = name.partition(".")[0]
        if name not in SPECIAL and component not in known:
            hint = did_you_mean(name, SPECIAL) if component == "step" else did_you_mean(component, known)
            raise ValueError(f"{spec['source']}: {key}: no component {component!r}; the system has "
                             f"{sorted(known)}{hint}")
    _check_variables(spec, system, observe)
    _check_figure_axes(spec)
    step_input = step.get("input", STEP_INPUT)
    check_values(spec, replace(system, components=tuple(replace(c, start_values={**c.start_values,
                                                                                 **fixed.get(c.name, {})})
                                                        for c in system.components)), step_input)
    _check_table(spec, system, record)
    _check_figure_cells(spec, columns)
    plan = SweepPlan(name=spec["name"], system=replace(system, components=components, record=tuple(sorted(record))),
                     stop_time=float(sim["stop_time"]), step=float(sim["step"]),
                     algorithm=sim.get("algorithm", "gauss-seidel"), step_input=step_input,
                     target=float(step.get("target", 1.0)), step_time=float(step.get("time", 0.0)),
                     metrics=tuple(spec["metrics"]), expressions=expressions, observe=observe,
                     settle=settle_of(spec),
                     presets=dict(spec.get("controllers", {})), parameter_names=tuple(columns))
    return plan, files, columns


def _check_variables(spec: dict, system: System, observe: dict) -> None:
    """Every varied, fixed, preset, observed and expression variable exists in its component's FMU: one line
    naming the file and the exact key before any run (else every run would fail the same way)."""
    from cosim.master.start_values import fmu_variables

    names = {c.name: fmu_variables(c.fmu) for c in system.components}
    wanted = [(key, n) for key, n, _, _ in column_values(spec["parameters"]) if n not in SPECIAL]
    wanted += [(f"start_values.{c}.{v}", f"{c}.{v}") for c, values in spec.get("start_values", {}).items()
               for v in values]
    wanted += [(f"controllers.{p}.{v}", f"ctrl.{v}") for p, values in spec.get("controllers", {}).items()
               for v in values]
    read = recorded_for(spec["metrics"], observe)
    given = spec.get("observe", {})
    wanted += [(f"observe.{key}" if key in given else f"observe.{key} (default, read by metrics)", name)
               for key, name in observe.items() if name in read or key in given]
    for name, text in spec.get("expressions", {}).items():
        wanted += [(f"expressions.{name}", n) for n in sorted(variables(parse_expression(text)))]
    wanted.append(("step.input", spec.get("step", {}).get("input", STEP_INPUT)))
    for key, name in wanted:
        component, _, variable = name.partition(".")
        if component not in names:
            raise ValueError(f"{spec['source']}: {key}: no component {component!r}; the system has {sorted(names)}")
        problem = array_problem(component, variable, names[component])
        if problem:
            raise ValueError(f"{spec['source']}: {key}: {problem}")
        if variable not in names[component]:
            raise ValueError(f"{spec['source']}: {key}: {component} has no variable {variable!r}"
                             + did_you_mean(variable, sorted(scalar_names(names[component]))))


def _check_figure_axes(spec: dict) -> None:
    """figure.x / figure.y name two different numeric grid parameters (checked after the parameters' names, so a
    typo in the grid gets its did-you-mean, not a complaint about the figure)."""
    figure = spec.get("figure") or {}
    if not figure:
        return
    grid = sorted(set(spec["parameters"].get("grid", {})) - {"controller"})
    for axis in ("x", "y"):
        if figure[axis]["parameter"] not in grid:
            raise ValueError(f"{spec['source']}: figure.{axis}.parameter: must be a numeric grid parameter {grid}, "
                             f"found {figure[axis]['parameter']!r}")
    if figure["x"]["parameter"] == figure["y"]["parameter"]:
        raise ValueError(f"{spec['source']}: figure.y.parameter: must differ from figure.x.parameter, found "
                         f"{figure['y']['parameter']!r} for both")


def _check_figure_cells(spec: dict, columns: dict) -> None:
    """Each cell of the map is one run per controller (checked after the values, which get their own refusals):
    any other varied parameter would put several runs in one cell, and the last drawn would hide the others."""
    figure = spec.get("figure") or {}
    if not figure:
        return
    axes = {figure["x"]["parameter"], figure["y"]["parameter"], "controller"}
    others = [name for name, column in columns.items() if name not in axes and len(np.unique(column)) > 1]
    if others:
        raise ValueError(f"{spec['source']}: figure: a map is drawn over figure.x and figure.y only, one run per "
                         f"cell and controller, but the sweep also varies {', '.join(map(repr, others))}; remove the "
                         "figure (the table has every run) or those parameters")


def _check_table(spec: dict, system: System, record) -> None:
    """Each run's recorded table (its metrics' and expressions' variables, or every output when none) within the
    master's bound (cosim.master.table_bound), refused before any run; one line naming the file."""
    from cosim.master.coupling import default_record
    from cosim.master.start_values import fmu_variables

    columns = len(record) or sum(len(default_record(c.name, fmu_variables(c.fmu).values())) for c in system.components)
    sim = spec["simulation"]
    bounded_table(round(sim["stop_time"] / sim["step"]), 1, columns, sim["step"], f"{spec['source']}: each run",
                  "a sweep records every step of its runs: shorten them, lengthen the step or record fewer variables")
