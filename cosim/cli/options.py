"""Checked argparse types for the `phd-cosim` options: every bad number names its option and what is allowed.

A checker raises argparse.ArgumentTypeError, which argparse reports as "argument --step: '-1' is not allowed;
..."; OneLineParser prints that as one line (no usage block) with exit code 2.
"""
from __future__ import annotations

import argparse
import math
import os
import re
from typing import Callable, Sequence

from cosim.platform.number_text import integer_from_text, number_from_text
from cosim.platform.text_forms import one_line

# '-1e-3', '-.5', '-inf': argparse's own pattern ('-1', '-0.5') takes these for options
_NUMBER = re.compile(r"^-([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr ('phd-cosim simulate: argument --step: ...'), exit 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {one_line(message)} (see {self.prog} --help)\n")


def _number(text: str) -> float:
    try:
        return number_from_text(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (ASCII digits, e.g. 0.5 or 1e-3)") from None


def finite(positive: bool = False, minimum: float | None = None) -> Callable[[str], float]:
    """A float that is finite (and > 0, or >= minimum)."""
    def check(text: str) -> float:
        value = _number(text)
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; it must be a finite number")
        if positive and not value > 0.0:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; it must be > 0")
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; it must be >= {minimum:g}")
        return value
    return check


def integer(minimum: int | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """A whole number within [minimum, maximum]."""
    def check(text: str) -> int:
        try:
            value = integer_from_text(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; it must be a whole number") \
                from None
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            allowed = (f"from {minimum} to {maximum}" if maximum is not None else f">= {minimum}")
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed; it must be a whole number {allowed}")
        return value
    return check


def join_negative_numbers(argv: Sequence[str], options_with_values: set[str]) -> list[str]:
    """['--step', '-1e-3'] -> ['--step=-1e-3'] for options that take a value, so a negative number reaches the
    option's checker (which then refuses it, or accepts it, with its own message) instead of argparse's
    'expected one argument'."""
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        if args[i] in options_with_values and i + 1 < len(args) and _NUMBER.match(args[i + 1]):
            out.append(f"{args[i]}={args[i + 1]}")
            i += 2
        else:
            out.append(args[i])
            i += 1
    return out


def options_with_values(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string of the parser and its subparsers that takes a value."""
    found: set[str] = set()
    for action in parser._actions:  # noqa: SLF001 - argparse exposes no public walk over its actions
        if action.option_strings and action.nargs != 0:
            found.update(action.option_strings)
        if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
            for sub in action.choices.values():
                found |= options_with_values(sub)
    return found


PATH_OPTIONS = ("out", "junit", "markdown", "json", "fmu_dir", "signals", "input", "system", "file", "result",
                "units_from", "paths")  # argparse dests that hold a file or folder the user named
MAYBE_NAMES = ("scenario",)  # a file, or the name of a bundled scenario: made absolute when it is a file


def absolute_paths(args: argparse.Namespace) -> argparse.Namespace:
    """Every path the user gave, made absolute against the working directory now, before any FMU code runs (an
    FMU may chdir() while it runs, which must not move where the results land). "-" (standard output) and blank
    names stay as they are, and so do the values of options that are not paths (`--json` of info is a switch)."""
    def absolute(value):
        if isinstance(value, str) and value.strip() and value != "-":  # blank names are refused as blank
            path = os.path.abspath(value)
            # `DIR/` names a folder (the output checks say so): abspath would drop the slash
            return path + os.sep if value.endswith(os.sep) and not path.endswith(os.sep) else path
        return value

    for name in PATH_OPTIONS:
        value = getattr(args, name, None)
        if isinstance(value, list):
            setattr(args, name, [absolute(v) for v in value])
        elif isinstance(value, str):
            setattr(args, name, absolute(value))
    for name in MAYBE_NAMES:
        value = getattr(args, name, None)
        if isinstance(value, str) and os.path.exists(value):
            setattr(args, name, os.path.abspath(value))
    return args
