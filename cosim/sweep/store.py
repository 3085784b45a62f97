"""The output folder of a sweep: rows streamed into part files as batches finish (so the client holds at most
one part's rows), the runs already done for --resume, and the final table in parameter order (CSV and npz),
written column by column through memory maps, never all rows in memory.

Layout: sweep.json (what was swept: a hash of the spec, the run count, the columns), parts/part-NNNNNN.npz (rows
in finishing order, each with its run index), results.csv and results.npz (one row per run, run order)."""
from __future__ import annotations

import json
import os
import shutil
import time
import zipfile
from pathlib import Path

import numpy as np

from cosim.platform.npz_files import open_npz
from cosim.platform.number_text import number_from_text
from cosim.formats.csv_lines import csv_line
from cosim.platform.tool_files import atomic_path

TEXT_COLUMNS = ("status", "error")
FLUSH_ROWS = 2000  # rows buffered in the client before they go to a part file ...
FLUSH_SECONDS = 2.0  # ... or this long after the last part file: a crash loses at most this much work [s]
FLUSH_SECONDS_VARIABLE = "PHD_COSIM_SWEEP_FLUSH_SECONDS"  # overrides FLUSH_SECONDS (0: a part file per batch)


def flush_seconds() -> float:
    """FLUSH_SECONDS, or the finite value >= 0 [s] in PHD_COSIM_SWEEP_FLUSH_SECONDS."""
    text = os.environ.get(FLUSH_SECONDS_VARIABLE, "").strip()
    if not text:
        return FLUSH_SECONDS
    try:
        value = number_from_text(text)
    except ValueError:
        value = -1.0
    if not 0.0 <= value < float("inf"):
        raise ValueError(f"environment variable {FLUSH_SECONDS_VARIABLE}={text!r}: expected a number of seconds >= 0")
    return value


class SweepOutputError(ValueError):
    """The output folder holds another sweep's results (refused, so --resume never mixes two sweeps)."""


class ResultStore:
    def __init__(self, out, manifest: dict, resume: bool):
        self.out = Path(out)
        self.parts = self.out / "parts"
        self.manifest = manifest
        self.buffer: list[dict] = []
        self.buffered = 0
        self.flushed_at = time.monotonic()
        self.flush_seconds = flush_seconds()
        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / "sweep.json"
        if path.is_file():
            old = json.loads(path.read_text())
            if resume and old.get("spec_hash") != manifest["spec_hash"]:
                raise SweepOutputError(f"{self.out}: --resume: the folder holds the results of another sweep (its "
                                       f"sweep.json has another spec hash); use a new --out")
            if not resume:
                shutil.rmtree(self.parts, ignore_errors=True)  # a fresh sweep replaces the old results
        elif resume and self.parts.is_dir():
            raise SweepOutputError(f"{self.out}: --resume: no sweep.json in the folder")
        self.parts.mkdir(exist_ok=True)
        with atomic_path(path) as temporary:
            temporary.write_text(json.dumps(manifest, indent=1))

    def done(self) -> np.ndarray:
        """done[i]: run i is in a part file already."""
        done = np.zeros(self.manifest["runs"], dtype=bool)
        for part in self._part_files():
            with open_npz(part) as data:
                done[data["index"]] = True
        return done

    def add(self, batch: dict) -> None:
        """Buffer a finished batch (columns); write a part file once FLUSH_ROWS rows are waiting."""
        self.buffer.append(batch)
        self.buffered += len(batch["index"])
        if self.buffered >= FLUSH_ROWS or time.monotonic() - self.flushed_at >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        if not self.buffer:
            return
        columns = {name: np.concatenate([b[name] for b in self.buffer]) for name in self.buffer[0]}
        for name in TEXT_COLUMNS:
            columns[name] = columns[name].astype(str)
        number = len(self._part_files())
        while (self.parts / f"part-{number:06d}.npz").exists():
            number += 1
        with atomic_path(self.parts / f"part-{number:06d}.npz") as temporary:
            with open(temporary, "wb") as f:
                np.savez(f, **columns)
        self.buffer, self.buffered, self.flushed_at = [], 0, time.monotonic()

    def _part_files(self) -> list[Path]:
        return sorted(self.parts.glob("part-*.npz"))

    def finish(self) -> dict:
        """Write results.csv and results.npz in run order; returns {'runs', 'failed', 'columns'}."""
        self.flush()
        names, n = self.manifest["columns"], self.manifest["runs"]
        parts = self._part_files()
        widths = {name: 1 for name in TEXT_COLUMNS}
        dtypes: dict[str, np.dtype] = {}
        seen = np.zeros(n, dtype=bool)
        for part in parts:  # pass 1: coverage and the widths of the text columns
            with open_npz(part) as data:
                seen[data["index"]] = True
                for name in names:
                    column = data[name]
                    if column.dtype.kind == "U":
                        widths[name] = max(widths.get(name, 1), column.dtype.itemsize // 4)
                    else:
                        dtypes.setdefault(name, column.dtype)
        if not seen.all():
            raise RuntimeError(f"{self.out}: {int((~seen).sum())} runs have no row (first: run "
                               f"{int(np.argmin(seen))})")
        work = self.out / ".final"
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        maps = {name: np.lib.format.open_memmap(work / f"{name}.npy", mode="w+", shape=(n,),
                                                dtype=dtypes.get(name, np.dtype(f"<U{widths.get(name, 1)}")))
                for name in names}
        for part in parts:  # pass 2: every row to its run's place
            with open_npz(part) as data:
                index = data["index"]
                for name in names:
                    maps[name][index] = data[name]
        failed = int(np.count_nonzero(maps["status"] != "ok"))
        for array in maps.values():
            array.flush()
        self._write_csv(maps, names)
        with atomic_path(self.out / "results.npz") as temporary:
            with zipfile.ZipFile(temporary, "w", zipfile.ZIP_STORED, allowZip64=True) as archive:
                for name in names:
                    archive.write(work / f"{name}.npy", f"{name}.npy")
        del maps
        shutil.rmtree(work, ignore_errors=True)
        return {"runs": n, "failed": failed, "columns": names}

    def _write_csv(self, maps: dict, names: list, block: int = 4096) -> None:
        n = self.manifest["runs"]
        with atomic_path(self.out / "results.csv") as temporary:
            with open(temporary, "w", encoding="utf-8", newline="") as f:
                f.write(csv_line(names))  # the tool's one CSV writer: every cell quoted as it needs
                for start in range(0, n, block):
                    columns = [maps[name][start:start + block].tolist() for name in names]
                    f.writelines(csv_line(row) for row in zip(*[[_text(v) for v in column] for column in columns]))


def _text(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def read_results(out) -> dict[str, np.ndarray]:
    """The final table of a sweep folder as {column: array}, in run order."""
    with open_npz(Path(out) / "results.npz") as data:
        return {name: data[name] for name in data.files}

