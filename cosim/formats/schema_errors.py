"""One formatter for every file schema: the first problem of a pydantic ValidationError as one line, `KEY: must be
ALLOWED, found VALUE` with the key path (`cases[2].pd.k`), the value and, for an unknown key, its close candidates.

A file kind whose messages read differently (the system file's `KEY = VALUE is not allowed; it must be ...`, the
expectations' `is not an expectation key`) passes its own Wording; what is said stays the same."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from pydantic import ValidationError

from cosim.formats.schema_types import describe
from cosim.platform.did_you_mean import did_you_mean

TAG = "<"  # the tags of discriminated unions are written <kind>: not keys of the file, left out of key paths


def key_path(loc) -> str:
    """('cases', 2, 'pd', 'k') -> 'cases[2].pd.k'; a dict key's own check ('[key]') names the mapping."""
    loc = list(loc)
    if loc and loc[-1] == "[key]":
        loc = loc[:-2]
    text = ""
    for part in loc:
        if isinstance(part, str) and part.startswith(TAG):
            continue
        text += f"[{part}]" if isinstance(part, int) else f".{part}" if text else str(part)
    return text


def _house_value(key: str, value, allowed: str, choices=None) -> str:
    hint = did_you_mean(value, choices) if choices and isinstance(value, str) else ""  # a misspelt word
    return f"{key}: must be {allowed}, found {describe(value)}{hint}" if key else \
        f"must be {allowed}, found {describe(value)}{hint}"


def _house_unknown(parent: str, key, allowed) -> str:
    where = f"{parent}.{key}" if parent else str(key)
    return f"{where}: unknown key{did_you_mean(key, allowed)} (allowed: {', '.join(sorted(map(str, allowed)))})"


@dataclass(frozen=True)
class Wording:
    """How a file kind says 'wrong value' (key, value, allowed) and 'unknown key' (parent path, key, allowed)."""

    value: Callable[..., str] = _house_value  # (key, value, allowed, choices=None: the words of a choice)
    unknown: Callable[[str, object, list], str] = _house_unknown


HOUSE = Wording()

# pydantic's own error types -> what is allowed (the rest keep pydantic's message)
ALLOWED = {
    "model_type": lambda ctx: "a mapping", "dict_type": lambda ctx: "a mapping", "list_type": lambda ctx: "a list",
    "string_type": lambda ctx: "text", "bool_type": lambda ctx: "true or false",
    "greater_than": lambda ctx: f"> {ctx['gt']}", "greater_than_equal": lambda ctx: f">= {ctx['ge']}",
    "less_than": lambda ctx: f"< {ctx['lt']}", "less_than_equal": lambda ctx: f"at most {ctx['le']}",
    "too_short": lambda ctx: ("a non-empty mapping" if ctx.get("field_type") == "Dictionary" else "a non-empty list")
    if ctx.get("min_length") == 1 else f"at least {ctx.get('min_length')} entries",
    "too_long": lambda ctx: f"at most {ctx.get('max_length')} entries",
    "literal_error": lambda ctx: f"one of {ctx.get('expected')}",
}


def _order(error: dict) -> int:
    """Unknown keys first (a misspelt key explains the value it should have carried), then as validated."""
    return 0 if error["type"] in ("unknown_key", "extra_forbidden") else 1


def first_problem(error: ValidationError, wording: Wording = HOUSE, at: str = "") -> str:
    """The first problem of `error` as one line (without the file name); `at`: the key path of what was validated
    inside its file (e.g. 'cases[0].expect')."""
    problem = sorted(error.errors(include_url=False), key=_order)[0]
    kind, loc, ctx = problem["type"], ((at,) if at else ()) + tuple(problem["loc"]), problem.get("ctx") or {}
    if kind == "unknown_key":
        return wording.unknown(key_path(loc), ctx["key"], ctx["allowed"])
    if kind == "extra_forbidden":
        return wording.unknown(key_path(loc[:-1]), loc[-1], [])
    key = key_path(loc)
    if "key" in ctx and kind in ("wrong_value", "refused"):
        sub = str(ctx["key"])
        key = f"{key}{sub}" if sub.startswith("[") else f"{key}.{sub}" if key else sub
    if kind == "wrong_value":
        return wording.value(key, ctx["value"], ctx["allowed"], ctx.get("choices"))
    if kind == "missing":
        return f"{key}: is missing"
    if kind in ALLOWED:
        return wording.value(key, problem["input"], ALLOWED[kind](ctx))
    message = " ".join(str(problem["msg"]).split())
    if kind.startswith("value_error") or kind == "assertion_error":
        message = message.split(", ", 1)[-1] if message.startswith(("Value error, ", "Assertion failed, ")) \
            else message
    return f"{key}: {message}" if key else message


def validated(model, data, source: str, error_type: type[Exception], wording: Wording = HOUSE, context=None,
              at: str = ""):
    """model.model_validate(data), or error_type('SOURCE: first problem') in one line."""
    validate = getattr(model, "model_validate", None) or model.validate_python  # a model or a TypeAdapter
    try:
        return validate(data, context=context)
    except ValidationError as error:
        raise error_type(f"{source}: {first_problem(error, wording, at)}") from None
