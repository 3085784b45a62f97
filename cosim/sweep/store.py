"""The output folder of a sweep: rows streamed into part files as batches finish (so the client holds at most
one part's rows), the runs already done for --resume, and the final table in parameter order (CSV and npz),
written column by column through memory maps, never all rows in memory.

Layout: sweep.json (what was swept: the identity of everything a run depends on (cosim.sweep.identity) and its
hash, the run count, the columns and their kinds), parts/part-NNNNNN.npz (rows in finishing order, each with its
run index, and the identity hash it was written under), results.csv and results.npz (one row per run, run order).

Every part is checked before its rows are used (--resume and the final table): it opens as an npz, has exactly
the columns of sweep.json with their kinds, one value per row in each, run indices in range and each run once
over all parts, the parameter values the sweep gives those runs, and the identity of this sweep. A part that
fails is refused in one line naming the file (SweepOutputError, exit 2 on the command line), never mixed in."""
from __future__ import annotations

import json
import os
import shutil
import time
import zipfile
from pathlib import Path

import numpy as np

from cosim.platform.bounded_read import read_bounded_bytes
from cosim.platform.json_text import loads_json
from cosim.platform.npz_files import npz_array, open_npz
from cosim.platform.number_text import number_from_text
from cosim.formats.csv_lines import csv_cell, csv_line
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
    """The output folder holds another sweep's results, or a damaged file (refused, so --resume never mixes two
    sweeps)."""


IDENTITY = "identity"  # the extra array of every part: the spec_hash it was written under
MANIFEST_MAX_BYTES = 64 * 10 ** 6  # a sweep.json is a few kB; its identity lists the FMUs' hashes
_DAMAGED = (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile)


class ResultStore:
    def __init__(self, out, manifest: dict, resume: bool, parameters: dict | None = None):
        """parameters: {name: every run's values}, checked against the parts' (None: not checked)."""
        self.out = Path(out)
        self.parts = self.out / "parts"
        self.manifest = manifest
        self.parameters = parameters or {}
        self.buffer: list[dict] = []
        self.buffered = 0
        self.flushed_at = time.monotonic()
        self.flush_seconds = flush_seconds()
        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / "sweep.json"
        if resume:
            if path.is_file():
                self._check_same_sweep(path)
            elif self.parts.is_dir():
                raise SweepOutputError(f"{self.out}: --resume: no sweep.json in the folder")
        else:
            shutil.rmtree(self.parts, ignore_errors=True)  # a fresh sweep replaces the old results
        self.parts.mkdir(exist_ok=True)
        if resume:
            self.done()  # every part checked before anything is written
        with atomic_path(path) as temporary:
            temporary.write_text(json.dumps(manifest, indent=1))

    def _check_same_sweep(self, path: Path) -> None:
        from cosim.sweep.identity import what_changed

        try:
            text = read_bounded_bytes(path, MANIFEST_MAX_BYTES, kind="sweep.json").decode("utf-8")
            old = loads_json(text, str(path))  # a folder anyone could write in: bounded size and depth
        except (OSError, ValueError) as error:
            raise SweepOutputError(f"{path}: --resume: cannot be read as a sweep.json ({error}); use a new --out, "
                                   f"or run without --resume to start again") from None
        if not isinstance(old, dict) or old.get("spec_hash") != self.manifest["spec_hash"]:
            changed = what_changed(old.get("identity") if isinstance(old, dict) else None,
                                   self.manifest["identity"])
            raise SweepOutputError(f"{self.out}: --resume: the folder holds the results of another sweep "
                                   f"({', '.join(changed) or 'its identity'} changed since they were written); use "
                                   f"a new --out, or run without --resume to start again")

    def done(self) -> np.ndarray:
        """done[i]: run i is in a part file already (every part checked, see the module)."""
        done = np.zeros(self.manifest["runs"], dtype=bool)
        for part in self._part_files():
            with self._open_part(part) as data:
                self._check_part(part, data, done)
        return done

    def _open_part(self, part: Path):
        try:
            return open_npz(part)  # the archive limits first (a part is a file anyone could have put there)
        except _DAMAGED as error:
            raise self._refused(part, f"cannot be read as an npz file ({' '.join(str(error).split())})") from None

    def _refused(self, part: Path, problem: str) -> SweepOutputError:
        return SweepOutputError(f"{part}: {problem}: it was not written by this sweep, or was damaged; remove it "
                                f"(--resume runs its runs again) or use a new --out")

    def _check_part(self, part: Path, data, seen: np.ndarray) -> np.ndarray:
        """The part's run indices after every check of the module's list; marks them in `seen`."""
        names, kinds = self.manifest["columns"], self.manifest.get("kinds", {})
        found = set(data.files)
        missing = sorted(({*names, IDENTITY}) - found)
        extra = sorted(found - {*names, IDENTITY})
        if missing or extra:
            raise self._refused(part, f"columns {missing} are missing" if missing else f"unknown columns {extra}")
        try:
            identity = npz_array(data, IDENTITY, str(part))  # each shape checked against its bytes first
            columns = {name: npz_array(data, name, str(part)) for name in names}
        except _DAMAGED as error:
            raise self._refused(part, f"cannot be read ({' '.join(str(error).split())})") from None
        if identity.shape != () or identity.dtype.kind != "U" or str(identity) != self.manifest["spec_hash"]:
            raise self._refused(part, "its identity is not this sweep's")
        index = columns["index"]
        if index.ndim != 1 or index.dtype.kind not in "iu":
            raise self._refused(part, f"column index is {index.dtype} of shape {index.shape}, not whole numbers")
        for name in names:
            column = columns[name]
            want = kinds.get(name)
            if column.shape != index.shape:
                raise self._refused(part, f"column {name} has {column.shape} values for {len(index)} rows")
            if want and column.dtype.kind != want and not (want in "iu" and column.dtype.kind in "iu"):
                raise self._refused(part, f"column {name} is of dtype {column.dtype}, expected kind {want!r}")
        runs = self.manifest["runs"]
        bad = (index < 0) | (index >= runs)
        if bad.any():
            raise self._refused(part, f"run index {int(index[bad][0])} is outside 0..{runs - 1}")
        unique, counts = np.unique(index, return_counts=True)
        twice = unique[counts > 1]
        if twice.size or seen[index].any():
            first = int(twice[0]) if twice.size else int(index[seen[index]][0])
            raise self._refused(part, f"run {first} has a row already")
        for name, values in self.parameters.items():
            expected = np.asarray(values)[index]
            given = columns[name]
            same = given == expected if given.dtype.kind == "U" or expected.dtype.kind == "U" else \
                np.isclose(given.astype(float), expected.astype(float), rtol=0.0, atol=0.0, equal_nan=True)
            if not np.all(same):
                row = int(np.argmin(same))
                raise self._refused(part, f"run {int(index[row])}: {name} = {given[row].item()!r}, but the sweep "
                                          f"gives {expected[row].item()!r}")
        seen[index] = True
        return index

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
        columns[IDENTITY] = np.array(self.manifest["spec_hash"])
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
        for part in parts:  # pass 1: every part checked, coverage and the widths of the text columns
            with self._open_part(part) as data:
                self._check_part(part, data, seen)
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
            with self._open_part(part) as data:
                index = data["index"]
                for name in names:
                    maps[name][index] = data[name]
        failed = int(np.count_nonzero(maps["status"] != "ok"))
        self._write_csv(maps, names)
        # unmapped, not flushed: a file read after its mapping is closed sees what was written through it (one page
        # cache); flushing (msync) would force every column to the disk only to be copied and deleted (75 ms of a
        # 1000-run sweep's 330 ms finish here). The archive itself is written to the disk (atomic_path).
        del maps
        with atomic_path(self.out / "results.npz") as temporary:
            with zipfile.ZipFile(temporary, "w", zipfile.ZIP_STORED, allowZip64=True) as archive:
                for name in names:
                    archive.write(work / f"{name}.npy", f"{name}.npy")
        shutil.rmtree(work, ignore_errors=True)
        return {"runs": n, "failed": failed, "columns": names}

    def _write_csv(self, maps: dict, names: list, block: int = 4096) -> None:
        n = self.manifest["runs"]
        with atomic_path(self.out / "results.csv") as temporary:
            with open(temporary, "w", encoding="utf-8", newline="") as f:
                f.write(csv_line(names))  # the tool's one CSV writer: every cell quoted as it needs
                for start in range(0, n, block):
                    columns = [_cells(maps[name][start:start + block]) for name in names]
                    f.writelines(",".join(row) + "\n" for row in zip(*columns))


def _cells(column: np.ndarray) -> list[str]:
    """A column's CSV cells: text quoted as it needs (csv_cell, once per distinct text: a status or a controller
    name repeats over the rows); a number's text (repr of a float, digits, True or False) never needs quotes, so it
    is written as it is."""
    values = column.tolist()
    if column.dtype.kind == "U":
        cells: dict[str, str] = {}
        return [cells[v] if v in cells else cells.setdefault(v, csv_cell(v)) for v in values]
    return [repr(v) for v in values] if column.dtype.kind == "f" else [str(v) for v in values]


def read_results(out) -> dict[str, np.ndarray]:
    """The final table of a sweep folder as {column: array}, in run order."""
    with open_npz(Path(out) / "results.npz") as data:
        return {name: npz_array(data, name, str(Path(out) / "results.npz")) for name in data.files}

