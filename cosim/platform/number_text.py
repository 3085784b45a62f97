"""The one reader of numbers typed as text (command-line options, environment variables, --set values): what
Python's float() and int() read, less what a person would not mean: `1_0` (10 to Python) and digits other than
ASCII (Python reads Arabic-Indic `١` or full-width `１` as numbers)."""
from __future__ import annotations


def plain_text(text: str) -> str:
    """`text`, or ValueError when it has `_` or a character outside ASCII."""
    if not isinstance(text, str) or "_" in text or not text.isascii():
        raise ValueError(f"{text!r} is not a number in ASCII digits")
    return text


def number_from_text(text: str) -> float:
    """float(text) for ASCII text without `_`; ValueError otherwise (inf and nan are read: callers bound them)."""
    return float(plain_text(text))


def integer_from_text(text: str) -> int:
    """int(text) for ASCII digits (an optional sign, surrounding spaces) without `_`; ValueError otherwise."""
    return int(plain_text(text).strip())


def is_integer_text(text: str) -> bool:
    """`text` is an optional sign and ASCII digits (no `.`, no exponent, no `_`)."""
    digits = text.strip().lstrip("+-")
    return digits.isascii() and digits.isdigit()


__all__ = ["integer_from_text", "is_integer_text", "number_from_text", "plain_text"]
