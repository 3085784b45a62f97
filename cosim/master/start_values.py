"""Start values, signals and recorded names checked against the FMUs' model descriptions before any run.

A start value is allowed on a parameter or an unconnected input, of the variable's type: a finite number for a
Real, a whole number within the 32-bit range for an Integer, true/false (or 1/0) for a Boolean, text for a String,
inside the declared min/max. Each refusal is one line naming where the value came from, component.variable,
the value and what is allowed; an unknown name lists the close candidates.
"""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

from cosim.master.discrete_signals import DISCRETE_TYPES, INT32_MAX, INT32_MIN, signal_problem
from cosim.master.fmi.variable_types import (INTEGER_RANGES, SCALARS_ONLY, array_problem, binary_value,
                                             loop_variables, scalar_names, scalar_value)
from cosim.master.system import System, split_name
from cosim.platform.did_you_mean import did_you_mean
from cosim.platform.model_description import read_model_description
from cosim.platform.number_text import integer_from_text, is_integer_text, number_from_text
from cosim.platform.wording import article

SETTABLE = ("parameter", "input")


class StartValueError(ValueError):
    """A start value, signal or recorded name does not fit its FMU; the message is one line."""


@lru_cache(maxsize=64)
def _variables(fmu: str, size: int, mtime: int) -> dict:
    return {v.name: v for v in loop_variables(read_model_description(fmu, validate=False))}


def fmu_variables(fmu) -> dict:
    """name -> fmpy ScalarVariable of the FMU file (cached while the file is unchanged)."""
    path = Path(fmu).resolve()
    stat = path.stat()
    return _variables(str(path), stat.st_size, stat.st_mtime_ns)


def find_variable(variables: dict, component: str, name: str):
    """The scalar variable `name` of `variables`; StartValueError for an array or an element of one (the master
    connects, records and sets scalars only) or an unknown name (close scalar names suggested)."""
    problem = array_problem(component, name, variables)
    if problem:
        raise StartValueError(problem)
    if name not in variables:
        raise StartValueError(f"component {component!r} has no variable {name!r}"
                              + did_you_mean(name, scalar_names(variables)))
    return variables[name]


def _bounds(v) -> tuple[float | None, float | None]:
    declared = getattr(v, "declaredType", None)
    low = v.min if v.min is not None else getattr(declared, "min", None)
    high = v.max if v.max is not None else getattr(declared, "max", None)
    items = [int(item.value) for item in getattr(declared, "items", None) or ()]
    if v.type == "Enumeration" and items:  # FMI 2.0: min and max default to the smallest and largest item
        low = min(items) if low is None else low
        high = max(items) if high is None else high
    return (None if low is None else float(low)), (None if high is None else float(high))


def enumeration_item(name: str, v, text: str) -> int:
    """The value of the item named `text` of Enumeration variable `v` (as SSP files and `--set mode=Auto` name
    them); StartValueError lists the items otherwise."""
    items = {item.name: int(item.value) for item in getattr(getattr(v, "declaredType", None), "items", None) or ()}
    if text not in items:
        raise StartValueError(f"{name} = {text!r} is not allowed; it is an Enumeration of the items "
                              f"{', '.join(f'{k} ({n})' for k, n in items.items()) or 'none'}"
                              + did_you_mean(text, list(items)))
    return items[text]


class OptionText(str):
    """A start value typed on a command line (`--set VAR=TEXT`): the variable's type decides how it is read."""


BOOLEAN_WORDS = {"true": True, "false": False, "1": True, "0": False}
NEEDS = {"Real": "a finite number", "Integer": "a whole number", "Enumeration": "a whole number or an item name",
         "Boolean": "true or false", "Float32": "a finite number",
         **{t: "a whole number" for t in INTEGER_RANGES}}  # what a start value of each type must be, for the messages


def read_option_text(name: str, v, text: str):
    """`text` as a value of variable `v`'s type: a String takes it as it is; a Boolean true/false/1/0 (any case);
    numbers in ASCII digits only (no `_`, as Python would allow); an Enumeration also an item name."""
    if v.type == "String":
        return str(text)
    word = text.strip()
    if v.type not in NEEDS and v.type not in ("Float32", *INTEGER_RANGES):
        return word
    if v.type == "Boolean" and word.lower() in BOOLEAN_WORDS:
        return BOOLEAN_WORDS[word.lower()]
    try:
        return integer_from_text(word) if is_integer_text(word) else number_from_text(word)
    except ValueError:
        pass
    if v.type == "Enumeration":
        return enumeration_item(name, v, word)
    raise StartValueError(f"{name} = {_shown(word)} is not allowed; it is {article(v.type)} and needs {NEEDS[v.type]}")


def _finite(number) -> bool:
    """A finite float, or an int a float can hold (10**400 cannot: math.isfinite raises OverflowError)."""
    try:
        return math.isfinite(number)
    except OverflowError:
        return False


def _shown(value) -> str:
    """repr(value), cut to 60 characters (with the length) when longer: a 5000-digit number fits a line."""
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:60]}... ({len(text)} characters)"


def coerce_start_value(component: str, v, value):
    """`value` as the Python type of variable `v` (float, int, bool or str; an Enumeration also by item name), or
    StartValueError saying why not."""
    name = f"{component}.{v.name}"
    if v.causality not in SETTABLE or v.variability == "constant":
        what = "a constant" if v.variability == "constant" else f"an {v.causality}" if v.causality[0] in "aeiou" \
            else f"a {v.causality}"
        raise StartValueError(f"{name} is {what}; only parameters and inputs take start values (found {value!r})")
    if getattr(v, "shape", ()):
        raise StartValueError(f"{name} is an array (dimensions {list(v.shape)}); {SCALARS_ONLY} (found "
                              f"{_shown(value)})")
    if v.type == "Binary":  # FMI 3.0: bytes, or hex text on a command line or in a file
        return binary_value(name, value, StartValueError)
    if isinstance(value, OptionText):
        value = read_option_text(name, v, value)
    if isinstance(value, str) and v.type in ("Real", "Integer", "Boolean"):
        raise StartValueError(f"{name} = {_shown(value)} is not allowed; it is {article(v.type)} and needs "
                              f"{NEEDS[v.type]}")
    if isinstance(value, str) and v.type == "Enumeration":
        value = enumeration_item(name, v, value)
    if v.type == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
            raise StartValueError(f"{name} = {_shown(value)} is not allowed; it is a Real and needs a finite number")
        value = float(value)
    elif v.type in ("Integer", "Enumeration"):
        integral = isinstance(value, int) or (isinstance(value, float) and math.isfinite(value) and value.is_integer())
        if isinstance(value, bool) or not integral:
            raise StartValueError(f"{name} = {value!r} is not allowed; it is an {v.type} and needs a whole number")
        value = int(value)
        if not INT32_MIN <= value <= INT32_MAX:
            raise StartValueError(f"{name} = {_shown(value)} is not allowed; an {v.type} must lie in the 32-bit range "
                                  f"{INT32_MIN} .. {INT32_MAX}")
    elif v.type == "Boolean":
        if not (isinstance(value, bool) or (isinstance(value, (int, float)) and value in (0, 1))):
            raise StartValueError(f"{name} = {value!r} is not allowed; it is a Boolean and needs true or false")
        value = bool(value)
    elif v.type == "String":
        if not isinstance(value, str):
            raise StartValueError(f"{name} = {value!r} is not allowed; it is a String and needs text")
        return value
    elif v.type in INTEGER_RANGES or v.type == "Float32":  # FMI 3.0's other numbers, range-checked for their type
        value = scalar_value(name, v.type, value, StartValueError)
    else:
        raise StartValueError(f"{name} is {article(v.type)}; only Real (Float64, Float32), Integer (Int8 .. UInt64), "
                              "Enumeration, Boolean, String and Binary variables can be set here")
    low, high = _bounds(v)
    if v.type != "Boolean" and ((low is not None and value < low) or (high is not None and value > high)):
        allowed = f"{low:g} .. {high:g}" if low is not None and high is not None else \
            (f">= {low:g}" if low is not None else f"<= {high:g}")
        raise StartValueError(f"{name} = {value!r} is outside its declared range {allowed}")
    return value


def check_system(system: System, signals_source: str | None = None) -> System:
    """The system with every start value coerced to its variable's type; StartValueError for the first start value,
    signal or recorded name that does not fit (unknown, wrong causality or type, out of range, connected input).
    `signals_source` (a file name) prefixes the messages about signals and recorded names."""
    from dataclasses import replace

    by_name = {c.name: c for c in system.components}
    variables = {c.name: fmu_variables(c.fmu) for c in system.components if Path(c.fmu).is_file()}
    connected = {c.target: c.source for c in system.connections}

    def lookup(qualified: str, what: str):
        component, variable = split_name(qualified)
        if component not in by_name:
            raise StartValueError(f"{what} {qualified}: no component named {component!r}"
                                  + did_you_mean(component, by_name))
        if component not in variables:
            return None  # a missing FMU is reported by the run with its own message
        try:
            return find_variable(variables[component], component, variable)
        except StartValueError as error:
            raise StartValueError(f"{what} {qualified}: {error}") from None

    components = []
    for c in system.components:
        values = {}
        for name, value in c.start_values.items():
            v = lookup(f"{c.name}.{name}", "start value for")
            if v is not None and f"{c.name}.{name}" in connected:
                raise StartValueError(f"{c.name}.{name} is an input connected to {connected[f'{c.name}.{name}']}; a "
                                      f"connected input takes no start value (found {value!r})")
            values[name] = value if v is None else coerce_start_value(c.name, v, value)
        components.append(replace(c, start_values=values))
    origin = f"{signals_source}: " if signals_source else ""
    for target in system.signals:
        v = lookup(target, f"{origin}signal on")
        if v is None:
            continue
        if v.causality != "input" or v.type not in ("Real",) + DISCRETE_TYPES:
            article = "an" if v.type[0] in "AEIOU" else "a"
            raise StartValueError(f"{origin}signal on {target}: it is {article} {v.type} {v.causality}; signals "
                                  "drive Real, Integer, Enumeration and Boolean inputs")
        problem = signal_problem(system.signals[target], v.type) if v.type != "Real" else None
        if problem:
            raise StartValueError(f"{origin}signal on {target}: {problem}")
        if target in connected:
            raise StartValueError(f"{origin}signal on {target}: the input is connected to {connected[target]}; an "
                                  "input takes a connection or a signal, not both")
    for qualified in system.record:
        lookup(qualified, f"{origin}recorded variable")
    return replace(system, components=tuple(components))


__all__ = ["StartValueError", "check_system", "coerce_start_value", "find_variable",
           "fmu_variables"]
