"""The one glob matcher for names typed by users (`check -k`, `plot VAR`, `--record`): fnmatch's rules, with the
pattern's length bounded, since fnmatch's translation of a pattern is quadratic in its length (50 kB of `[*`
takes a minute)."""
from __future__ import annotations

import fnmatch

MAX_PATTERN = 1_000  # characters of one pattern; a variable name or an expectation id is far shorter
GLOB_CHARACTERS = "*?["


class PatternError(ValueError):
    """A pattern is longer than MAX_PATTERN; the message names the option, the length and the limit."""


def check_pattern(pattern: str, option: str) -> str:
    """`pattern`, or PatternError when it is longer than MAX_PATTERN (`option` names where it was given)."""
    if len(pattern) > MAX_PATTERN:
        raise PatternError(f"{option} {shown_pattern(pattern)}: a pattern may have at most {MAX_PATTERN} characters")
    return pattern


def shown_pattern(pattern: str) -> str:
    """The pattern quoted for a message, cut to 80 characters (with its length) when longer."""
    return repr(pattern) if len(pattern) <= 80 else f"{pattern[:60]!r}... ({len(pattern)} characters)"


def is_glob(pattern: str) -> bool:
    return any(c in pattern for c in GLOB_CHARACTERS)


def glob_filter(names, pattern: str, option: str) -> list[str]:
    """The names the glob `pattern` matches (case-sensitive, fnmatch's rules), in their order."""
    check_pattern(pattern, option)
    return fnmatch.filter(names, pattern) if is_glob(pattern) else [n for n in names if n == pattern]


def glob_matches(name: str, pattern: str, option: str) -> bool:
    """The glob `pattern` matches the whole `name` (case-sensitive)."""
    return fnmatch.fnmatchcase(name, check_pattern(pattern, option))


__all__ = ["MAX_PATTERN", "PatternError", "check_pattern", "glob_filter", "glob_matches", "is_glob", "shown_pattern"]
