"""Building blocks of the file schemas (pydantic v2): a strict base model that refuses unknown keys with a
did-you-mean, and the value types the files use. A number is an int or a float, never a bool, and finite (an int
too large for a float is not); YAML `1` is a number where a number is wanted. Every refusal is a pydantic error
that cosim.formats.schema_errors turns into one line."""
from __future__ import annotations

import math
from typing import Annotated, ClassVar

from pydantic import BaseModel, BeforeValidator, ConfigDict, PlainValidator, model_validator
from pydantic_core import PydanticCustomError


def is_number(value) -> bool:
    """An int or a float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def finite(value) -> bool:
    """A number that is finite as a float (10**400 is not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def describe(value) -> str:
    """How a wrong value is quoted in a message: its repr and, for text, that it is text."""
    try:
        text = repr(value)
    except ValueError:  # an int past Python's digit limit
        text = f"an integer of {value.bit_length()} bits"
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} (text)" if isinstance(value, str) else f"{text} ({type(value).__name__})" \
        if isinstance(value, (list, dict)) else text


def wrong(allowed: str, value, key=None) -> PydanticCustomError:
    """A value of the wrong type or range: the formatter words it as 'KEY: must be ALLOWED, found VALUE' (key: a
    sub-key of where it was raised)."""
    context = {"allowed": allowed, "value": value}
    return PydanticCustomError("wrong_value", "must be {allowed}", context if key is None else {**context, "key": key})


def refused(message: str, key=None) -> PydanticCustomError:
    """A refusal said in full: the formatter writes 'KEY: MESSAGE' (key: a sub-key of where it was raised)."""
    return PydanticCustomError("refused", message, None if key is None else {"key": key})


class Schema(BaseModel):
    """A mapping of known keys, of strict types: an unknown key is refused with its close candidates before any
    value is looked at."""

    # defer_build: a model's validator is built when it first validates, not at import (a run reads one kind of file)
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, defer_build=True)
    MAPPING: ClassVar[str] = "a mapping"  # what the refusal of a value that is no mapping asks for
    MISSING: ClassVar[str] = "needs {key}"  # the refusal of a missing required key ({key}, {keys})

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if not isinstance(data, dict):
            raise wrong(cls.MAPPING, data)
        allowed = cls.keys()
        for key in data:
            if not isinstance(key, str):
                raise refused(f"{describe(key)} is not a key (keys are text)")
            if key not in allowed and cls.model_config.get("extra") == "forbid":
                raise PydanticCustomError("unknown_key", "unknown key", {"key": key, "allowed": allowed})
        for name, field in cls.model_fields.items():
            key = field.alias or name
            if field.is_required() and key not in data:
                raise refused(cls.MISSING.format(key=key, keys=", ".join(k for k in allowed if k != "kind"),
                                                 kind=data.get("kind")))
        return data

    @classmethod
    def keys(cls) -> list[str]:
        """The keys a file may use here (aliases where a key is a Python word, e.g. `from`)."""
        return [field.alias or name for name, field in cls.model_fields.items()]


def _number(value):
    if not finite(value):
        raise wrong("a finite number", value)
    return value


WHOLE_FLOAT_LIMIT = 2 ** 53  # a float below it that is a whole number is that integer exactly


def _integer(value):
    """An int; a whole float such as 1e3 (a YAML 1.2 float) is its integer, so a bound (Field(le=...), a step
    budget) says a too large count is too large instead of "not an integer"."""
    if isinstance(value, float) and value.is_integer() and abs(value) < WHOLE_FLOAT_LIMIT:
        return int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise wrong("a finite integer", value)
    return value


def _text(value):
    if not isinstance(value, str):
        raise wrong("text", value)
    return value


def _non_empty_text(value):
    if not isinstance(value, str) or not value.strip():
        raise wrong("non-empty text", value)
    return value


def _flag(value):
    if not isinstance(value, bool):
        raise wrong("true or false", value)
    return value


Number = Annotated[float, PlainValidator(_number)]    # finite int or float, kept as read; Field(gt=0) bounds it
Integer = Annotated[int, BeforeValidator(_integer)]   # a whole number of any size (bounded with Field(le=...))
Text = Annotated[str, BeforeValidator(_text)]
NonEmptyText = Annotated[str, BeforeValidator(_non_empty_text)]
Flag = Annotated[bool, BeforeValidator(_flag)]


class StartValues(Schema):
    """FMU variable -> finite number; the names and types are checked against the FMU (cosim.master.start_values).
    A subclass declares the keys it needs (e.g. a PD case's k and b)."""

    model_config = ConfigDict(extra="allow", strict=True, frozen=True)
    __pydantic_extra__: dict[str, Number]


def one_of(choices, allowed: str | None = None):
    """A word from `choices`; `allowed` words the refusal (default: 'one of a, b')."""
    choices = tuple(choices)

    def check(value):
        if not isinstance(value, str) or value not in choices:
            raise PydanticCustomError("wrong_value", "must be {allowed}", {
                "allowed": allowed or f"one of {', '.join(choices)}", "value": value, "choices": choices})
        return value

    return Annotated[str, BeforeValidator(check)]
