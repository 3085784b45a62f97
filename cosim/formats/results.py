"""Write result tables: full-precision CSV (values round-trip exactly) and .npz with metadata, atomically (see
cosim.platform.tool_files: `-` is standard output, devices and FIFOs are written through, symbolic links followed)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from cosim.platform.tool_files import STDOUT, output_file


CSV_CHUNK_ROWS = 4096


def write_csv(result: np.ndarray, path) -> Path:
    """First column `time`, then one column per `component.variable`; shortest round-trip float text."""
    with output_file(path, "w") as f:
        f.write(",".join(result.dtype.names) + "\n")
        for start in range(0, len(result), CSV_CHUNK_ROWS):  # Python floats for one chunk at a time, not all rows
            f.write("".join(",".join(map(repr, row)) + "\n" for row in result[start:start + CSV_CHUNK_ROWS].tolist()))
    return Path(path)


def read_csv(path) -> np.ndarray:
    """A table written by write_csv, as the same structured array."""
    with open(path) as f:
        names = f.readline().strip().split(",")
        rows = [tuple(float(x) for x in line.split(",")) for line in f if line.strip()]
    return np.array(rows, dtype=[(n, np.float64) for n in names])


def write_npz(result: np.ndarray, path, metadata: dict) -> Path:
    """`result` (structured array) and `metadata` (JSON text) in one compressed .npz."""
    with output_file(path, "wb") as f:
        np.savez_compressed(f, result=result, metadata=np.array(json.dumps(metadata, sort_keys=True)))
    return Path(path)


def read_npz(path) -> tuple[np.ndarray, dict]:
    with np.load(path, allow_pickle=False) as data:
        return data["result"], json.loads(str(data["metadata"]))


def write_result(result: np.ndarray, path, metadata: dict) -> Path:
    """By the file's suffix: .npz (with metadata) or CSV; `-` writes CSV to standard output."""
    if str(path) != STDOUT and Path(path).suffix == ".npz":
        return write_npz(result, path, metadata)
    return write_csv(result, path)


__all__ = ["read_csv", "read_npz", "write_csv", "write_npz", "write_result"]
