"""The one reader of CSV files from users (signal tables, --input tables, result files handed to plot): every
problem the csv module or the file raises (a field over the csv field limit, a NUL byte, text that is not UTF-8,
a file that cannot be read) becomes one ValueError naming the file and the line."""
from __future__ import annotations

import csv
from pathlib import Path


def read_csv_rows(path, where: str | None = None) -> list[list[str]]:
    """Every row of the CSV file at `path` as lists of cells (`where` names it in messages, default its path)."""
    where = where or str(path)
    rows: list[list[str]] = []
    try:
        with Path(path).open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            try:
                rows.extend(reader)
            except csv.Error as error:
                raise ValueError(f"{where}: line {reader.line_num + 1}: not a CSV row: {error}") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{where}: is not UTF-8 text (byte {error.start}); a table is a text (CSV) file") from None
    except OSError as error:
        raise ValueError(f"{where}: cannot be read: {error.strerror or error}") from None
    return rows


def read_csv_header(path, where: str | None = None) -> list[str]:
    """The first row of the CSV file at `path` alone (a result's column names, for checks before its rows are
    read); the same one-line ValueErrors as read_csv_rows."""
    where = where or str(path)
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
