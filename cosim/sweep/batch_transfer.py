"""A batch's rows as they travel from a dask worker to the client: every column a plain numpy array (pickled out
of band, no per-row objects), `status` as int8 codes and the error texts of the failed rows only. The rows a
client unpacks are those of the batch the worker ran, value for value and type for type (strings as numpy
unicode arrays, as the result store writes them)."""
from __future__ import annotations

import numpy as np

STATUSES = ("ok", "failed")  # code -> status; a run's row has one of these
_CODE = {status: code for code, status in enumerate(STATUSES)}


def pack(batch: dict | None) -> dict | None:
    """`batch` (cosim.sweep.runner.run_batch's columns, `status` and `error` object arrays) for the trip: status
    codes, and {'errors_at': positions of the rows with an error text, 'errors': those texts}."""
    if batch is None:
        return None
    status = batch["status"]
    unknown = sorted({str(s) for s in status} - set(_CODE))
    if unknown:
        raise ValueError(f"a batch row has status {unknown[0]!r}; a row's status is one of {STATUSES}")
    error = batch["error"]
    at = np.flatnonzero([bool(text) for text in error]).astype(np.int64)
    packed = {name: column for name, column in batch.items() if name not in ("status", "error")}
    packed["status"] = np.array([_CODE[s] for s in status], dtype=np.int8)
    packed["errors_at"], packed["errors"] = at, np.array([str(error[i]) for i in at], dtype=str)
    packed["order"] = tuple(batch)  # the columns' order, kept
    return packed


def unpack(packed: dict | None) -> dict | None:
    """The batch's columns again, `status` and `error` as numpy unicode arrays."""
    if packed is None:
        return None
    codes, errors = packed["status"], packed["errors"]
    width = max(len(STATUSES[code]) for code in np.unique(codes))  # as wide as its longest status, as str() makes it
    error = np.zeros(len(codes), dtype=errors.dtype if len(errors) else "<U1")
    error[packed["errors_at"]] = errors
    texts = {"status": np.array(STATUSES, dtype=f"<U{width}")[codes], "error": error}
    return {name: texts[name] if name in texts else packed[name] for name in packed["order"]}


def run_packed(plan, files: dict, first: int, columns: dict) -> dict | None:
    """A dask task: cosim.sweep.runner.run_batch on the worker, its rows packed for the trip back."""
    import time

    from cosim.sweep.runner import run_batch

    batch = run_batch(plan, files, first, columns)
    started = time.perf_counter()
    packed = pack(batch)
    if packed is not None:
        packed["pack_s"] = time.perf_counter() - started  # what the trip cost the worker [s] (the client counts it)
    return packed
