"""What a sweep's results depend on, as digests, so --resume continues only the sweep that wrote the folder.

The identity has parts, each a sha256 (32 hex digits): `spec` (the sweep file's content as loaded), `system` (the
system every run starts from, as built: components with their start values, FMUs by content hash, connections,
signals with their tables, what is recorded), `settings` (times, algorithm, step input, metrics, expressions,
observed variables, settling band, controller presets), `parameters` (every run's parameter values), `fmus` (the
FMUs' content hashes), `files` (the bytes of every file the system is read from: the SSP with every member
inside it such as its .ssv, and the signals file beside it, or its absence) and `tool` (this tool's version).
`system` is computed from the objects the runs use, so a value that reached them from any file (a CSV table named
by the signals file, a start value in an .ssv) is covered even when no file digest names it."""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np

from cosim.platform.version import package_version

PARTS = ("spec", "system", "settings", "parameters", "fmus", "files", "tool")


def canonical(value):
    """`value` as JSON-able data that is the same for equal values in any process (no hash-ordered sets, no
    memory addresses; floats by repr, arrays by dtype, shape and bytes)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"@": type(value).__name__,
                **{f.name: canonical(getattr(value, f.name)) for f in dataclasses.fields(value)
                   if f.metadata.get("value", True)}}
    if isinstance(value, dict):
        return {"@dict": sorted(([canonical(k), canonical(v)] for k, v in value.items()), key=json.dumps)}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    if isinstance(value, (set, frozenset)):
        return {"@set": sorted((canonical(v) for v in value), key=json.dumps)}
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        body = data.tobytes() if data.dtype.kind != "O" else json.dumps(canonical(data.tolist())).encode()
        return {"@array": [str(data.dtype), list(data.shape), hashlib.sha256(body).hexdigest()]}
    if isinstance(value, np.generic):
        return canonical(value.item())
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return {"@float": repr(value)} if not math.isfinite(value) else value
    if isinstance(value, Path):
        return {"@path": value.as_posix()}
    if callable(value):
        return {"@callable": f"{getattr(value, '__module__', '?')}.{getattr(value, '__qualname__', '?')}"}
    return {"@" + type(value).__name__: repr(value)}


def digest(value) -> str:
    text = json.dumps(canonical(value), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def file_digest(path) -> str:
    """sha256 of a file's bytes (32 hex digits), or 'absent'."""
    hashed = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                hashed.update(block)
    except FileNotFoundError:
        return "absent"
    return hashed.hexdigest()[:32]


def system_files(spec: dict) -> list[Path]:
    """The files the sweep's system is read from (none for the standard loop, whose FMUs are hashed as FMUs)."""
    from cosim.formats.signals_file import signals_file_for
    from cosim.sweep.spec import STANDARD_LOOP

    if spec["system"] == STANDARD_LOOP:
        return []
    path = Path(spec["source"]).parent / spec["system"]
    return [path, signals_file_for(path)]


def sweep_identity(spec: dict, plan, files: dict, columns: dict) -> dict:
    """{part: digest} of a planned sweep (see the module); `files` are {fmu key: path}, `columns` the parameter
    columns of every run."""
    settings = {name: getattr(plan, name) for name in ("stop_time", "step", "algorithm", "step_input", "target",
                                                        "step_time", "metrics", "expressions", "observe", "settle",
                                                        "presets", "parameter_names")}
    folder = Path(spec["source"]).parent
    return {"spec": digest({k: v for k, v in spec.items() if k != "source"}),
            "system": digest(plan.system),
            "settings": digest(settings),
            "parameters": digest(columns),
            "fmus": digest(sorted(files)),
            "files": {_name(path, folder): file_digest(path) for path in system_files(spec)},
            "tool": package_version()}


def identity_hash(identity: dict) -> str:
    return digest(identity)


def what_changed(old: dict, new: dict) -> list[str]:
    """The parts (and files by name) whose digests differ between two identities, in words."""
    if not isinstance(old, dict):
        return ["the folder's sweep.json has no identity (written by an older version)"]
    changed = []
    for part in PARTS:
        if part == "files":
            before, after = old.get("files"), new["files"]
            if not isinstance(before, dict):
                before = {}
            for name in sorted(set(before) | set(after)):
                if before.get(name) != after.get(name):
                    changed.append(f"the file {name}" + (" (now absent)" if after.get(name) == "absent" else ""))
        elif old.get(part) != new[part]:
            changed.append({"tool": "the tool's version", "fmus": "the FMUs"}.get(part, f"the {part}"))
    return changed


def _name(path: Path, folder: Path) -> str:
    try:
        return path.relative_to(folder).as_posix()
    except ValueError:
        return str(path)
