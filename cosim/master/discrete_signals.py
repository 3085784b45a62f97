"""Signals on Integer, Enumeration and Boolean inputs: which signals may drive them and the values they may take.

A discrete input is held between switching instants, as fmpy holds its discrete input columns: it takes a
constant, a step or a table with interpolation 'hold' (each row's value from its own time on, the last row of a
repeated time). Every value must be a whole number in the 32-bit range (Integer, Enumeration) or 0/1 (Boolean);
a ramp, a sine, a chirp or a linear table would give values between whole numbers and is refused. A Python
callable is checked at each call (discrete_value).
"""
from __future__ import annotations

import math

from cosim.platform.wording import article

INT32_MIN, INT32_MAX = -2 ** 31, 2 ** 31 - 1
DISCRETE_TYPES = ("Integer", "Enumeration", "Boolean")


def allowed_values(kind: str) -> str:
    """What a `kind` input ('Integer', 'Enumeration', 'Boolean') takes, in words."""
    return "0 or 1 (false/true)" if kind == "Boolean" else f"whole numbers in {INT32_MIN} .. {INT32_MAX}"


def fits(kind: str, value) -> bool:
    """Whether the number `value` is one a `kind` input takes."""
    if kind == "Boolean":
        return value in (0, 1)
    try:
        return math.isfinite(value) and float(value).is_integer() and INT32_MIN <= value <= INT32_MAX
    except (TypeError, ValueError):
        return False


def signal_problem(signal, kind: str) -> str | None:
    """Why `signal` cannot drive a `kind` input (one clause), or None when it can."""
    from cosim.master.signals import Constant, FromCallable, Step, Table  # loaded where a run has signals

    if isinstance(signal, FromCallable):
        return None  # checked value by value while it runs
    if isinstance(signal, Constant):
        values = {"value": signal.value}
    elif isinstance(signal, Step):
        values = {"before": signal.before, "after": signal.after}
    elif isinstance(signal, Table):
        if signal.interpolation != "hold":
            return (f"a table with interpolation {signal.interpolation!r} gives values between its rows; "
                    f"{article(kind)} input needs interpolation 'hold'")
        values = {f"values[{i}]": v for i, v in enumerate(signal.values)}
    else:
        return (f"a {type(signal).__name__.lower()} signal gives values between whole numbers; {article(kind)} "
                "input takes a constant, a step or a table with interpolation 'hold'")
    for key, value in values.items():
        if not fits(kind, value):
            return f"{key} = {value!r} is not allowed; {article(kind)} input takes {allowed_values(kind)}"
    return None


def discrete_value(kind: str, value, target: str, t: float) -> int:
    """`value` as the int an FMI setter of a `kind` input takes; ValueError naming the input and the time [s]."""
    if not fits(kind, value):
        raise ValueError(f"signal on {target}: its value {value!r} at t = {t!r} s is not allowed; {article(kind)} "
                         f"input takes {allowed_values(kind)}")
    return int(value)
