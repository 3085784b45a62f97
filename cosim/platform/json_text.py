"""JSON text from others (the metadata of an .npz result) parsed at a bounded depth: the parser recurses once
per level, so a text nested 100,000 deep is refused in one line before it is parsed."""
from __future__ import annotations

import json
import re

MAX_DEPTH = 64  # levels of [ and {; phd-cosim's metadata has 3
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)
_BRACKET = re.compile(r"[\[\]{}]")


def json_depth(text: str) -> int:
    """The deepest nesting of [ and { in `text`, outside strings."""
    depth = deepest = 0
    for bracket in _BRACKET.findall(_STRING.sub("", text)):
        depth += 1 if bracket in "[{" else -1
        deepest = max(deepest, depth)
    return deepest


def loads_json(text: str, where: str, max_depth: int = MAX_DEPTH):
    """json.loads(text); ValueError naming `where` when it nests deeper than max_depth or is not JSON."""
    if json_depth(text) > max_depth:
        raise ValueError(f"{where}: JSON nested more than {max_depth} levels deep")
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError) as error:
        raise ValueError(f"{where}: not valid JSON: {' '.join(str(error).split())}") from None


__all__ = ["MAX_DEPTH", "json_depth", "loads_json"]
