"""Every value a sweep will set, checked against the FMUs' model descriptions before any run: each value of each
grid or zip column, the bounds of each sampled range, each preset and fixed start value, the step input and its
target. A value is allowed on a parameter or an unconnected input that no signal drives, of the variable's type
(whole numbers for an Integer, true/false for a Boolean) and inside its declared min/max (the rules of
cosim.master.start_values). Then a dry initialization of the base system and of each preset lets the FMUs refuse what
they refuse at fmi2ExitInitializationMode. Each refusal is one line naming the file, the key and the value."""
from __future__ import annotations

from dataclasses import replace

from cosim.master.dry_run import InitializationRefused, dry_initialize
from cosim.master.start_values import StartValueError, coerce_start_value, fmu_variables
from cosim.master.system import System
from cosim.sweep.parameters import axis_values

SPECIAL = ("controller", "step.target", "step.time")


class SweepValueError(ValueError):
    """A value of a sweep file does not fit its variable; the message is one line."""


def column_values(parameters: dict):
    """(key, parameter name, values to check, sampled?) of every column: a grid or zip axis gives all its values,
    a sampled range its two bounds."""
    for group in ("grid", "zip"):
        for name, axis in (parameters.get(group) or {}).items():
            yield f"parameters.{group}.{name}", name, axis_values(axis), False
    for method in ("random", "lhs"):
        for name, r in ((parameters.get(method) or {}).get("ranges") or {}).items():
            low, high = (r[0], r[1]) if isinstance(r, list) else (r["from"], r["to"])
            yield f"parameters.{method}.ranges.{name}", name, [low, high], True


def check_values(spec: dict, system: System, step_input: str) -> None:
    """SweepValueError on the first value of the sweep file that its variable cannot take (see the module)."""
    source = spec["source"]
    variables = {c.name: fmu_variables(c.fmu) for c in system.components}
    connected = {c.target: c.source for c in system.connections}
    driven = set(system.signals)

    def check(key: str, name: str, value, sampled: bool = False, step: bool = False, bounds=None):
        """step: `value` is the step's target, set on the step input itself; bounds: a sampled range's."""
        component, _, variable = name.partition(".")
        v = variables[component][variable]
        shown = f"{value!r}"
        if step:
            pass
        elif name == step_input:
            raise SweepValueError(f"{source}: {key}: {name} is the step input (step.input); vary step.target or "
                                  f"step.time instead (found {shown})")
        elif name in connected:
            raise SweepValueError(f"{source}: {key}: {name} is an input connected to {connected[name]}; a connected "
                                  f"input takes no value (found {shown})")
        elif name in driven:
            raise SweepValueError(f"{source}: {key}: {name} is an input driven by a signal; it takes no value "
                                  f"(found {shown})")
        if sampled and v.type in ("Integer", "Enumeration", "Boolean"):
            raise SweepValueError(f"{source}: {key}: {name} is {'a' if v.type[0] == 'B' else 'an'} {v.type}; sampled "
                                  f"values are not whole: vary it in grid or zip (found range {list(bounds)!r})")
        try:
            return coerce_start_value(component, v, value)
        except StartValueError as error:
            raise SweepValueError(f"{source}: {key}: {error}") from None

    _check_step_input(source, variables, connected, step_input)
    for key, name, values, sampled in column_values(spec["parameters"]):
        if name in SPECIAL:
            if name == "step.target":
                for value in values:
                    check(key, step_input, value, step=True)
            stop = spec["simulation"]["stop_time"]
            for value in values if name == "step.time" else ():
                if not 0.0 <= value < stop:
                    raise SweepValueError(f"{source}: {key}: step.time = {value!r} s is not allowed; the step must "
                                          f"come at 0 <= t < simulation.stop_time = {stop!r} s")
            continue
        for value in values:
            check(key, name, value, sampled, bounds=values)
    fixed = spec.get("start_values") or {}
    for component, values in fixed.items():
        for variable, value in values.items():
            check(f"start_values.{component}.{variable}", f"{component}.{variable}", value)
    for preset, values in (spec.get("controllers") or {}).items():
        for variable, value in values.items():
            check(f"controllers.{preset}.{variable}", f"ctrl.{variable}", value)
    check("step.target", step_input, (spec.get("step") or {}).get("target", 1.0), step=True)
    _dry_initialize(spec, system)


def _check_step_input(source: str, variables: dict, connected: dict, name: str) -> None:
    component, _, variable = name.partition(".")
    v = variables[component][variable]
    if v.causality != "input" or v.type != "Real":
        raise SweepValueError(f"{source}: step.input: {name} is {'an' if v.type[0] in 'AEIOU' else 'a'} {v.type} "
                              f"{v.causality}; the step drives a Real input")
    if name in connected:
        raise SweepValueError(f"{source}: step.input: {name} is connected to {connected[name]}; the step drives an "
                              "unconnected input")


def _dry_initialize(spec: dict, system: System) -> None:
    """Initialize the base system (with start_values), then component ctrl with each preset: the FMUs' own refusal
    names the key that set the values."""
    source = spec["source"]
    fixed = spec.get("start_values") or {}
    for component in system.components:
        try:
            dry_initialize(replace(system, components=(component,)))
        except InitializationRefused as error:
            key = f"start_values.{component.name}" if component.name in fixed else f"the base system's {component.name}"
            raise SweepValueError(f"{source}: {key}: {component.name} refuses its start values at initialization: "
                                  f"{error}") from None
    ctrl = next((c for c in system.components if c.name == "ctrl"), None)
    for preset, values in (spec.get("controllers") or {}).items():
        if ctrl is None:
            break
        try:
            dry_initialize(replace(system, components=(replace(ctrl, start_values={**ctrl.start_values, **values}),)))
        except InitializationRefused as error:
            raise SweepValueError(f"{source}: controllers.{preset}: ctrl refuses these values at initialization: "
                                  f"{error}") from None
