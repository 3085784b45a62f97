"""The one CSV line writer of the tool (result tables, sweep tables, input tables handed to the master): cells
joined by `,`, a cell holding `,`, `"`, a line break (CR, LF) or surrounding spaces quoted as the csv module
quotes (`"a,b"`, a quote inside doubled), so that Python's csv.reader, pandas and spreadsheet programs read the
same cells back; lines end in `\\n`."""
from __future__ import annotations

import re
from typing import Iterable

NEEDS_QUOTES = re.compile(r'[,"\r\n]|^\s|\s$')


def csv_cell(text: str) -> str:
    """`text` as one CSV cell."""
    return '"' + text.replace('"', '""') + '"' if NEEDS_QUOTES.search(text) else text


def csv_line(cells: Iterable[str]) -> str:
    """One CSV line (with its `\\n`) of text cells."""
    return ",".join(map(csv_cell, cells)) + "\n"


__all__ = ["csv_cell", "csv_line"]
