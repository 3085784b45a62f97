"""Write result tables: full-precision CSV (values and their types round-trip exactly: float64 Reals, int32 Integers
and Enumerations, bool Booleans) and .npz with metadata, atomically (see
cosim.platform.tool_files: `-` is standard output, devices and FIFOs are written through, symbolic links followed)."""
from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from cosim.platform.csv_rows import read_csv_rows
from cosim.platform.npz_files import npz_array, open_npz
from cosim.formats.csv_lines import csv_line
from cosim.platform.tool_files import STDOUT, output_file


CSV_CHUNK_ROWS = 4096
INT32 = (-2 ** 31, 2 ** 31 - 1)
INTEGER_TEXT = re.compile(r"[+-]?[0-9]+")
BOOLEAN_TEXT = {"True": True, "False": False}


def write_csv(result: np.ndarray, path) -> Path:
    """First column `time`, then one column per `component.variable`; Reals in shortest round-trip float text
    (always with a `.` or an exponent, or nan/inf), Integers and Enumerations as integers (`9`), Booleans `True` /
    `False` (fmpy's text). The header is written by cosim.formats.csv_lines (a name holding `,`, `"`, a line break
    or surrounding spaces quoted as in the csv module), so it reads back as the same names."""
    with output_file(path, "w") as f:
        f.write(csv_line(result.dtype.names))
        for start in range(0, len(result), CSV_CHUNK_ROWS):  # Python values for one chunk at a time, not all rows
            # tolist gives Python floats, ints and bools: repr writes 9.0, 9 and True
            f.write("".join(",".join(map(repr, row)) + "\n" for row in result[start:start + CSV_CHUNK_ROWS].tolist()))
    return Path(path)


def read_csv(path) -> np.ndarray:
    """A table written by write_csv, as the same structured array: the header is read as by the csv module; `time`
    is float64; another column is bool when every cell is `True` or `False`, int32 when every cell is an integer
    (digits, no `.` or exponent: write_csv writes a Real as `9.0`) within 32 bits, float64 otherwise (and when the
    table has no rows). ValueError names the file and the line of a row that does not fit."""
    lines = read_csv_rows(path)
    names = lines[0] if lines else None
    if not names or names[0] != "time":
        raise ValueError(f"{path}: the first column must be 'time', not {names[0] if names else None!r}")
    if len(set(names)) != len(names):
        seen: set[str] = set()  # one pass: a header of 100,000 names
        twice = next(n for n in names if n in seen or seen.add(n))
        raise ValueError(f"{path}: the header names the column {twice!r} twice")
    rows = []
    for line, row in enumerate(lines[1:], start=2):
        if not row or (len(row) == 1 and not row[0].strip()):
            continue
        if len(row) != len(names):
            raise ValueError(f"{path}: line {line} has {len(row)} cells, the header {len(names)}")
        rows.append(row)
    columns = list(zip(*rows)) if rows else [() for _ in names]
    table = np.empty(len(rows), dtype=[(n, _column_type(n, cells)) for n, cells in zip(names, columns)])
    for name, cells in zip(names, columns):
        table[name] = _parse(path, name, cells, table.dtype[name])
    return table


def _column_type(name: str, cells) -> np.dtype:
    if name == "time" or not cells:
        return np.dtype(np.float64)
    if all(c in BOOLEAN_TEXT for c in cells):
        return np.dtype(np.bool_)
    if all(INTEGER_TEXT.fullmatch(c) and INT32[0] <= int(c) <= INT32[1] for c in cells):
        return np.dtype(np.int32)
    return np.dtype(np.float64)


def _parse(path, name: str, cells, dtype: np.dtype) -> list:
    if dtype == np.bool_:
        return [BOOLEAN_TEXT[c] for c in cells]
    if dtype == np.int32:
        return [int(c) for c in cells]
    try:
        return [float(c) for c in cells]
    except ValueError:
        bad = next(c for c in cells if not _is_float(c))
        raise ValueError(f"{path}: column {name!r}: {bad!r} is not a number") from None


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# The .npy header of a structured array names every field (about 20 bytes + the name per column); numpy refuses
# headers over 10,000 bytes unless told (a few hundred columns). This bound reads every table write_npz writes up to
# about a million columns, and still refuses a planted header that would take gigabytes to parse [bytes].
NPZ_HEADER_LIMIT = 64 * 2 ** 20


def write_npz(result: np.ndarray, path, metadata: dict) -> Path:
    """`result` (structured array) and `metadata` (JSON text) in one compressed .npz."""
    import json  # an .npz's metadata; a CSV needs none

    with output_file(path, "wb") as f, warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Stored array in format", UserWarning)  # > 65535-byte header: npy 2.0
        np.savez_compressed(f, result=result, metadata=np.array(json.dumps(metadata, sort_keys=True)))
    return Path(path)


def read_npz(path) -> tuple[np.ndarray, dict]:
    """(structured array, metadata) of a file written by write_npz, however many columns (headers up to
    NPZ_HEADER_LIMIT bytes): the fields keep their types."""
    from cosim.platform.json_text import loads_json

    with open_npz(path, max_header_size=NPZ_HEADER_LIMIT) as data:  # a zip from anyone: archive limits first
        result = npz_array(data, "result", str(path), NPZ_HEADER_LIMIT)  # shape checked against its bytes
        metadata = loads_json(str(npz_array(data, "metadata", str(path), NPZ_HEADER_LIMIT)), f"{path}: metadata")
        return result, metadata


def write_result(result: np.ndarray, path, metadata: dict) -> Path:
    """By the file's suffix: .npz (with metadata) or CSV; `-` writes CSV to standard output."""
    if str(path) != STDOUT and Path(path).suffix == ".npz":
        return write_npz(result, path, metadata)
    return write_csv(result, path)


__all__ = ["read_csv", "read_npz", "write_csv", "write_npz", "write_result"]
