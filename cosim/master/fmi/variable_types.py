"""How the master's loops see a variable's type, whatever the FMI version: the FMI 2.0 type names.

The loops, start-value checks and records key on 'Real', 'Integer', 'Enumeration', 'Boolean' and 'String'. An
FMI 3.0 variable of the type that is the same value (Float64 = Real, Int32 = Integer, Enumeration, Boolean, String)
is seen under that name; the other FMI 3.0 types (Float32, Int8 .. UInt64, Binary, Clock) keep their own, which
the loops refuse by name where they cannot carry them. `storage` is the value's exact type (FMI 3.0 spelling,
FMI 2.0 Real = Float64, Integer = Int32), which a connection requires equal at both ends."""
from __future__ import annotations

import math

from cosim.platform.wording import article

LOOP_TYPES = {"Float64": "Real", "Int32": "Integer", "Enumeration": "Enumeration", "Boolean": "Boolean",
              "String": "String"}
FMI2_STORAGE = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Enumeration", "Boolean": "Boolean",
                "String": "String"}
FLOAT32_MAX = 3.4028234663852886e38  # (2 - 2**-23) * 2**127, the largest finite float32
FLOAT32_OVERFLOW = 2.0**128 - 2.0**103  # FLOAT32_MAX + half its ulp: from here on, rounding to float32 gives inf
INTEGER_RANGES = {"Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1),
                  "UInt16": (0, 2**16 - 1), "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
                  "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}


class LoopVariable:
    """An FMI 3.0 variable of fmpy's model description as the loops see it: every attribute of fmpy's variable,
    `type` as the loops name it (LOOP_TYPES), `storage` its FMI 3.0 type, `shape` its dimensions' sizes where
    they are fixed numbers (() for a scalar)."""

    __slots__ = ("_variable", "type", "storage", "shape")

    def __init__(self, variable, md=None):
        self._variable = variable
        self.storage = variable.type
        self.type = LOOP_TYPES.get(variable.type, variable.type)
        self.shape = tuple(_size(d, md) for d in (variable.dimensions or ()))

    def __getattr__(self, name):
        return getattr(self._variable, name)

    def __repr__(self) -> str:
        return f"LoopVariable({self._variable.name!r}, {self.storage})"


def _size(dimension, md) -> int | None:
    if dimension.start is not None:
        return int(dimension.start)
    reference = getattr(dimension, "variable", None)
    start = getattr(reference, "start", None)
    return int(start) if start is not None else None


def loop_variables(md) -> list:
    """md's variables as the loops see them: FMI 2.0's as fmpy reads them, FMI 3.0's as LoopVariable."""
    if str(md.fmiVersion) != "3.0":
        return list(md.modelVariables)
    return [LoopVariable(v, md) for v in md.modelVariables]


def storage_of(variable) -> str:
    """The exact type of a variable's value (FMI 3.0 spelling; FMI 2.0 Real is Float64, Integer Int32)."""
    return getattr(variable, "storage", None) or FMI2_STORAGE.get(variable.type, variable.type)


def scalar_value(name: str, storage: str, value, error=ValueError):
    """`value` as fmpy's fmi3Set<storage> takes it, range-checked for the integer types; Binary from bytes or hex
    text ('0a ff', '0x0aff'); `error` (an exception class) naming `name` otherwise."""
    if storage in ("Float32", "Float64"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise error(f"{name} = {value!r} is not allowed; it is {article(storage)} and needs a number")
        try:
            value = float(value)
        except OverflowError:  # an int beyond any float (10**400)
            value = math.inf
        if not math.isfinite(value):
            raise error(f"{name} = {value!r} is not allowed; it is {article(storage)} and needs a finite number")
        if storage == "Float32" and abs(value) >= FLOAT32_OVERFLOW:
            raise error(f"{name} = {value!r} is not allowed; a Float32 holds at most {FLOAT32_MAX!r} in magnitude "
                        "(values that round to it are taken)")
        return value
    if storage in INTEGER_RANGES or storage == "Enumeration":
        if isinstance(value, bool) or not (isinstance(value, int) or isinstance(value, float) and value.is_integer()):
            raise error(f"{name} = {value!r} is not allowed; it is {article(storage)} and needs a whole "
                                     "number")
        low, high = INTEGER_RANGES.get(storage, INTEGER_RANGES["Int64"])
        if not low <= int(value) <= high:
            raise error(f"{name} = {value!r} is not allowed; {article(storage)} lies in {low} .. {high}")
        return int(value)
    if storage == "Boolean":
        return bool(value)
    if storage == "String":
        return str(value)
    if storage == "Binary":
        return binary_value(name, value, error)
    raise error(f"{name} is {article(storage)}; it cannot be set")


def binary_value(name: str, value, error=ValueError) -> bytes:
    """A Binary value from bytes or hex text (pairs of hex digits, spaces allowed, an optional 0x)."""
    if isinstance(value, (bytes, bytearray)):
        return bytes(value)
    text = str(value).strip()
    text = text[2:] if text.lower().startswith("0x") else text
    try:
        return bytes.fromhex(text)
    except ValueError:
        raise error(f"{name} = {value!r} is not allowed; a Binary needs hex text (pairs of hex digits, "
                                 "e.g. '0a ff')") from None


SCALARS_ONLY = "this master connects, records and sets FMI 3.0 scalars only"


def array_problem(component: str, name: str, variables: dict) -> str | None:
    """The refusal of `name` when it is an array of `variables` (name -> variable) or an element of one ('y[1]',
    'y[1,2]', not itself a variable: an FMI 2.0 scalar may be named 'x[1]'); None otherwise."""
    v = variables.get(name)
    if v is None and "[" in name:
        base = name.split("[", 1)[0]
        v = variables.get(base)
        if v is not None and getattr(v, "shape", ()):
            return (f"{component}.{base} is an array (dimensions {list(v.shape)}); {SCALARS_ONLY} (found "
                    f"{component}.{name}: an element of it)")
        return None
    if v is not None and getattr(v, "shape", ()):
        return f"{component}.{name} is an array (dimensions {list(v.shape)}); {SCALARS_ONLY}"
    return None


def scalar_names(variables: dict) -> list[str]:
    """The names of `variables` (name -> variable) that are not arrays: what a suggestion may offer."""
    return [name for name, v in variables.items() if not getattr(v, "shape", ())]
