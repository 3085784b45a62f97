"""`--set COMP.VAR=VALUE`: parsed, merged into a System's start values, and checked against the FMUs, each bad
item refused in one line that quotes it."""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

from cosim.master.start_values import StartValueError, check_system
from cosim.platform.did_you_mean import did_you_mean
from cosim.master.system import System

BOOLEANS = {"true": True, "false": False}


def parse_sets(items: Sequence[str]) -> dict[str, dict]:
    """['comp.var=value', ...] -> {comp: {var: int, float, bool or text}}; ValueError names a malformed item. Text
    that is no number stays text: the variable's type decides (cosim.master.start_values.coerce_start_value)."""
    values: dict[str, dict] = {}
    for item in items:
        target, equals, text = item.partition("=")
        component, dot, variable = target.partition(".")
        if not (equals and dot and component and variable):
            raise ValueError(f"--set {item!r}: expected component.variable=number")
        text = text.strip()
        if text.lower() in BOOLEANS:
            number = BOOLEANS[text.lower()]
        else:
            try:
                if "_" in text:  # Python reads 1_0 as 10; nobody means that on a command line
                    raise ValueError(text)
                number = int(text) if text.lstrip("+-").isdigit() else float(text)
            except ValueError:
                number = text  # a String's text or an Enumeration's item name; a number type refuses it, by name
        values.setdefault(component, {})[variable] = number
    return values


def apply_sets(system: System, items: Sequence[str]) -> System:
    """`system` with the --set items as start values, every one checked against its FMU's model description
    (variable known, a parameter or unconnected input, its type, 32-bit Integers, declared min/max)."""
    sets = parse_sets(items)
    known = [c.name for c in system.components]
    for name in sets:
        if name not in known:
            raise ValueError(f"--set: no component named {name!r}; the system has {sorted(known)}"
                             + did_you_mean(name, known))
    checked = {c.name: dict(c.start_values) for c in system.components}
    for item in items:  # one at a time, so the message quotes the item
        (component, values), = parse_sets([item]).items()
        alone = replace(system, components=tuple(replace(c, start_values=values if c.name == component else {})
                                                 for c in system.components), signals={}, record=())
        try:
            coerced = {c.name: c for c in check_system(alone).components}[component].start_values
        except StartValueError as error:
            raise StartValueError(f"--set {item}: {error}") from None
        checked[component].update(coerced)
    return replace(system, components=tuple(replace(c, start_values=checked[c.name]) for c in system.components))


__all__ = ["apply_sets", "parse_sets"]
