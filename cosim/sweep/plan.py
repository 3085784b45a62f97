"""What every worker needs to run any run of a sweep, as picklable data: the base system with its FMUs named by
content hash (workers on other machines get the bytes, not a path), the simulation settings and the metrics."""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..system import System
from .expressions import parse_expression, variables
from .metrics import recorded_for
from .parameters import parameter_columns
from .spec import OBSERVE_DEFAULTS, STANDARD_LOOP, settle_of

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


def loop_fmus(choice: str, fmu_dir: Path, python: dict | None = None, reuse: bool = False) -> dict:
    """The standard loop's {'controller', 'plant'} FMUs: `choice` 'native' (the C twins, built into fmu_dir with
    gcc), 'python' (the pythonfmu FMUs `python`, else built into fmu_dir) or 'auto' (native when they build).
    With `reuse` (--resume) the FMUs already in fmu_dir are taken: a rebuild differs in its zip timestamps."""
    names = {"native": ("PHDController_native.fmu", "ArmPlant_native.fmu"),
             "python": ("PHDController.fmu", "ArmPlant.fmu")}
    for kind in ("native", "python") if choice == "auto" else (choice,):
        found = {"controller": fmu_dir / names[kind][0], "plant": fmu_dir / names[kind][1]}
        if reuse and all(p.is_file() for p in found.values()):
            return {k: str(v) for k, v in found.items()}
    if choice != "python":
        try:
            from fmu_src.native_build import NativeBuildError, build_controller_native
            from plants.build import build_plant_native

            try:
                return {"controller": str(build_controller_native(fmu_dir)), "plant": str(build_plant_native(fmu_dir))}
            except (NativeBuildError, OSError) as error:
                if choice == "native":
                    raise ValueError(f"fmus: native: the C twins do not build here: {error}") from None
        except ImportError:
            if choice == "native":
                raise ValueError("fmus: native: this installation has no native FMU builder") from None
    if python:
        return dict(python)
    from ..paper import build_fmus

    return build_fmus(fmu_dir)


def base_system(spec: dict, fmu_dir: Path, fmus: dict | None = None, reuse: bool = False) -> System:
    """The standard loop (of `fmus` {'controller', 'plant'} if given, else of loop_fmus(spec's `fmus`, default
    auto)) or the SSP named by `system` (relative to the sweep file), with the signals file beside the SSP if
    there is one."""
    if spec["system"] == STANDARD_LOOP:
        from ..scenarios.standard_loop import standard_closed_loop

        chosen = fmus or loop_fmus(spec.get("fmus", "auto"), fmu_dir, None, reuse)
        return standard_closed_loop(chosen["controller"], chosen["plant"])
    from ..signals_file import read_signals_file, signals_file_for
    from ..ssp import read_ssp

    path = Path(spec["source"]).parent / spec["system"]
    system = read_ssp(path, fmu_dir)
    if signals_file_for(path).is_file():
        signals, record = read_signals_file(signals_file_for(path))
        system = replace(system, signals=signals, record=record or system.record)
    return system


def make_plan(spec: dict, fmu_dir, fmus: dict | None = None, reuse: bool = False) -> tuple[SweepPlan, dict, dict]:
    """(plan, {fmu key: local path}, parameter columns) of a checked sweep spec."""
    system = base_system(spec, Path(fmu_dir), fmus, reuse)
    fixed = spec.get("start_values", {})
    known = {c.name for c in system.components}
    for name in fixed:
        if name not in known:
            raise ValueError(f"{spec['source']}: start_values.{name}: no component {name!r}; the system has "
                             f"{sorted(known)}")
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
    for name in columns:
        component = name.partition(".")[0]
        if name not in ("controller", "step.target", "step.time") and component not in known:
            raise ValueError(f"{spec['source']}: parameters: {name}: no component {component!r}; the system has "
                             f"{sorted(known)}")
    _check_variables(spec, system, columns, record)
    plan = SweepPlan(name=spec["name"], system=replace(system, components=components, record=tuple(sorted(record))),
                     stop_time=float(sim["stop_time"]), step=float(sim["step"]),
                     algorithm=sim.get("algorithm", "gauss-seidel"), step_input=step.get("input", STEP_INPUT),
                     target=float(step.get("target", 1.0)), step_time=float(step.get("time", 0.0)),
                     metrics=tuple(spec["metrics"]), expressions=expressions, observe=observe,
                     settle=settle_of(spec),
                     presets=dict(spec.get("controllers", {})), parameter_names=tuple(columns))
    return plan, files, columns


def _check_variables(spec: dict, system: System, columns: dict, record: set) -> None:
    """Every varied, fixed, preset and observed variable exists in its component's FMU: one line naming the file
    and the key before any run (else every run would fail the same way)."""
    import difflib

    from fmpy import read_model_description

    names = {c.name: {v.name for v in read_model_description(str(c.fmu), validate=False).modelVariables}
             for c in system.components}
    wanted = [(f"parameters: {n}", n) for n in columns if n not in ("controller", "step.target", "step.time")]
    wanted += [(f"start_values.{c}.{v}", f"{c}.{v}") for c, values in spec.get("start_values", {}).items()
               for v in values]
    wanted += [(f"controllers.{p}.{v}", f"ctrl.{v}") for p, values in spec.get("controllers", {}).items()
               for v in values]
    wanted += [("observe / expressions / step.input", n) for n in sorted(record)]
    wanted.append(("step.input", spec.get("step", {}).get("input", STEP_INPUT)))
    for key, name in wanted:
        component, _, variable = name.partition(".")
        if component not in names:
            raise ValueError(f"{spec['source']}: {key}: no component {component!r}; the system has {sorted(names)}")
        if variable not in names[component]:
            near = difflib.get_close_matches(variable, sorted(names[component]), n=1)
            raise ValueError(f"{spec['source']}: {key}: {component} has no variable {variable!r}"
                             + (f"; did you mean {near[0]!r}?" if near else ""))
