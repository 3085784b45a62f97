"""The one reader of CSV files from users (signal tables, --input tables, result files handed to plot): every
problem the csv module or the file raises (a field over the csv field limit, a NUL byte, text that is not UTF-8,
a file that cannot be read, a device or folder, more than PHD_COSIM_CSV_MAX_MB) becomes one ValueError naming the
file and the line. The file is read in bounded chunks: `--input` naming /dev/zero, or a link to it, is refused."""
from __future__ import annotations

import csv
import io
from pathlib import Path

from cosim.platform.bounded_read import read_bounded_bytes, regular_file_problem, size_limit_from_environment

MAX_MB_VARIABLE = "PHD_COSIM_CSV_MAX_MB"
DEFAULT_MAX_MB = 256  # [MB = 10**6 bytes]: 10**6 rows of 10 columns of full-precision numbers is about 200 MB


def read_csv_rows(path, where: str | None = None) -> list[list[str]]:
    """Every row of the CSV file at `path` as lists of cells (`where` names it in messages, default its path)."""
    where = where or str(path)
    rows: list[list[str]] = []
    data = read_bounded_bytes(path, size_limit_from_environment(MAX_MB_VARIABLE, DEFAULT_MAX_MB), where,
                              kind="CSV file", limit_hint=f"set {MAX_MB_VARIABLE} to raise it if you trust this file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ValueError(f"{where}: is not UTF-8 text (byte {error.start}); a table is a text (CSV) file") from None
    del data
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        rows.extend(reader)
    except csv.Error as error:
        raise ValueError(f"{where}: line {reader.line_num + 1}: not a CSV row: {error}") from None
    return rows


def read_csv_header(path, where: str | None = None) -> list[str]:
    """The first row of the CSV file at `path` alone (a result's column names, for checks before its rows are
    read); the same one-line ValueErrors as read_csv_rows."""
    where = where or str(path)
    problem = regular_file_problem(path)  # a device or pipe has no end to read a first line from
    if problem:
        raise ValueError(f"{where}: {problem}")
    try:
        with Path(path).open(newline="", encoding="utf-8") as f:
            try:
                return next(csv.reader(f), [])
            except csv.Error as error:
                raise ValueError(f"{where}: line 1: not a CSV row: {error}") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{where}: is not UTF-8 text (byte {error.start}); a table is a text (CSV) file") from None
    except OSError as error:
        raise ValueError(f"{where}: cannot be read: {error.strerror or error}") from None


__all__ = ["read_csv_header", "read_csv_rows"]
