"""The project's one did-you-mean hint: close candidates for a misspelt name (difflib, case-insensitive too)."""
from __future__ import annotations

MAX_NAME = 200  # characters compared by difflib


def close_names(name, candidates, n: int = 3) -> list[str]:
    """Up to n candidates close to `name` (difflib ratio >= 0.6); a candidate equal but for case comes first.
    difflib compares in time quadratic in the lengths: a name over MAX_NAME characters, or the candidates of
    more than MAX_NAME characters, get the case-insensitive match only."""
    import difflib  # loaded where a name is misspelt, not by every run

    candidates = [str(c) for c in candidates]
    name = str(name)
    close = difflib.get_close_matches(name, [c for c in candidates if len(c) <= MAX_NAME], n=n, cutoff=0.6) \
        if len(name) <= MAX_NAME else []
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
