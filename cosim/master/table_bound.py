"""The bound on a run's recorded table: rows x columns x 8 bytes held in memory, checked before any step.

Every recorded value is kept as a double (cosim.master.observers.recorder), the time column included: a run of
`steps` macro steps recording every `every`-th needs (steps // every + 1) x (columns + 1) x 8 bytes. The default
bound is 4 GB, or half the physical memory where that is less; PHD_COSIM_TABLE_MAX_MB (megabytes, 10^6 bytes)
sets it (raise it for a machine that has the memory, or record fewer columns or rows).
"""
from __future__ import annotations

import os

from cosim.platform.number_text import plain_text

DEFAULT_MAX_BYTES = 4 * 10 ** 9
VARIABLE = "PHD_COSIM_TABLE_MAX_MB"


class TableTooLarge(ValueError):
    """A run whose recorded table would pass the bound; the message names steps, columns, interval and bytes."""


def physical_memory() -> int | None:
    """Bytes of physical memory, None where the platform does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return None


def max_table_bytes() -> int:
    """The bound [bytes]: PHD_COSIM_TABLE_MAX_MB x 10^6 if set, else min(4 GB, half the physical memory)."""
    text = os.environ.get(VARIABLE)
    if text is not None and text.strip():
        try:
            number = float(plain_text(text))
        except ValueError:
            number = -1.0
        if not 0 < number < float("inf"):
            raise TableTooLarge(f"environment variable {VARIABLE}={text!r}: expected a positive number (megabytes)")
        return int(number * 10 ** 6)
    memory = physical_memory()
    return min(DEFAULT_MAX_BYTES, memory // 2) if memory else DEFAULT_MAX_BYTES


def table_bytes(steps: int, every: int, columns: int) -> int:
    """Bytes of the recorded table: (steps // every + 1) rows of (columns + 1) doubles (time first)."""
    return (steps // every + 1) * (columns + 1) * 8


def bounded_table(steps: int, every: int, columns: int, step: float, what: str = "",
                  remedy: str = "record fewer variables or rows: record_every, --output-interval") -> int:
    """table_bytes(...), refused with TableTooLarge above max_table_bytes() (what: who asks, put in front of the
    message; remedy: what the asker can change). The single place the table bound lives: every run (command line,
    API, sweeps) checks here."""
    need, bound = table_bytes(steps, every, columns), max_table_bytes()
    if need > bound:
        interval = f"every {every} steps ({every * step!r} s)" if every > 1 else "every step"
        raise TableTooLarge(f"{what + ': ' if what else ''}{steps} macro steps recorded {interval} is "
                            f"{steps // every + 1} rows x {columns + 1} columns (time and {columns} variables) x 8 "
                            f"bytes = {need / 1e6:.6g} MB; at most {bound / 1e6:.6g} MB per run ({remedy}; or "
                            f"set {VARIABLE})")
    return need
