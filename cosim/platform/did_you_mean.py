"""The project's one did-you-mean hint: close candidates for a misspelt name (difflib, case-insensitive too)."""
from __future__ import annotations

import difflib


def close_names(name, candidates, n: int = 3) -> list[str]:
    """Up to n candidates close to `name` (difflib ratio >= 0.6); a candidate equal but for case comes first."""
    candidates = [str(c) for c in candidates]
    name = str(name)
    close = difflib.get_close_matches(name, candidates, n=n, cutoff=0.6)
    lower = {c.lower(): c for c in candidates}
    if name.lower() in lower and lower[name.lower()] not in close:
        close.insert(0, lower[name.lower()])
    return close[:n]


def did_you_mean(name, candidates, n: int = 3, parenthesized: bool = False) -> str:
    """"; did you mean 'J'?" (or " (did you mean 'J'?)"), or "" when nothing is close."""
    close = close_names(name, candidates, n)
    if not close:
        return ""
    hint = f"did you mean {' or '.join(repr(c) for c in close)}?"
    return f" ({hint})" if parenthesized else f"; {hint}"
