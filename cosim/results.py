"""Write result tables: full-precision CSV (values round-trip exactly) and .npz with metadata, atomically."""
from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside `path`; on success it replaces `path`, on failure it is removed, so a
    crash never leaves a truncated file under the final name."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    os.close(fd)
    try:
        yield Path(temporary)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def write_csv(result: np.ndarray, path) -> Path:
    """First column `time`, then one column per `component.variable`; shortest round-trip float text."""
    with atomic_path(path) as temporary, open(temporary, "w") as f:
        f.write(",".join(result.dtype.names) + "\n")
        for row in result.tolist():
            f.write(",".join(map(repr, row)) + "\n")
    return Path(path)


def read_csv(path) -> np.ndarray:
    """A table written by write_csv, as the same structured array."""
    with open(path) as f:
        names = f.readline().strip().split(",")
        rows = [tuple(float(x) for x in line.split(",")) for line in f if line.strip()]
    return np.array(rows, dtype=[(n, np.float64) for n in names])


def write_npz(result: np.ndarray, path, metadata: dict) -> Path:
    """`result` (structured array) and `metadata` (JSON text) in one compressed .npz."""
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as f:
            np.savez_compressed(f, result=result, metadata=np.array(json.dumps(metadata, sort_keys=True)))
    return Path(path)


def read_npz(path) -> tuple[np.ndarray, dict]:
    with np.load(path, allow_pickle=False) as data:
        return data["result"], json.loads(str(data["metadata"]))


def write_result(result: np.ndarray, path, metadata: dict) -> Path:
    """By the file's suffix: .npz (with metadata) or CSV."""
    return write_npz(result, path, metadata) if Path(path).suffix == ".npz" else write_csv(result, path)
