"""`--set COMP.VAR=VALUE`: parsed, merged into a System's start values, and checked against the FMUs, each bad
item refused in one line that quotes it."""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

from cosim.master.start_values import OptionText, StartValueError, check_system
from cosim.platform.did_you_mean import did_you_mean
from cosim.master.system import System

def parse_sets(items: Sequence[str]) -> dict[str, dict]:
    """['comp.var=text', ...] -> {comp: {var: OptionText}}; ValueError names a malformed item. The text is read by
    the variable's type when the values are checked (cosim.master.start_values.read_option_text): a String keeps
    `3` as text, a Real reads it as a number, an Enumeration also takes an item name."""
    values: dict[str, dict] = {}
    for item in items:
        target, equals, text = item.partition("=")
        component, dot, variable = target.partition(".")
        if not (equals and dot and component and variable):
            raise ValueError(f"--set {item!r}: expected component.variable=number")
        values.setdefault(component, {})[variable] = OptionText(text)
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
            shown = item if len(item) <= 100 else f"{item[:60]}... ({len(item)} characters)"
            raise StartValueError(f"--set {shown}: {error}") from None
        checked[component].update(coerced)
    return replace(system, components=tuple(replace(c, start_values=checked[c.name]) for c in system.components))


__all__ = ["apply_sets", "parse_sets"]
