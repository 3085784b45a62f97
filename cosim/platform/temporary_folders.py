"""The tool's temporary folders (extracted FMUs, SSP contents, build staging): named
`phd-cosim-<what>.<pid>.<random>` in the system's temporary folder and removed on every exit that runs Python's
cleanup. A process killed outright (SIGKILL) cannot remove its own, so the first folder a process makes removes
those of this tool whose process is gone (and that belong to this user); a running process's are never touched."""
from __future__ import annotations

import atexit
import os
import re
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from cosim.platform.output_files import process_alive

_PATTERN = re.compile(r"^phd-cosim-[a-z]+\.(\d+)\.[A-Za-z0-9_]+$")
_swept = False
_LIVE: set[str] = set()  # this process's folders not yet removed


@atexit.register
def remove_all() -> None:
    """Remove every folder this process made and still has: the last guard when a signal's exception (SIGTERM,
    Ctrl-C) struck between making a folder and the block that removes it, or in the middle of removing it."""
    for folder in list(_LIVE):
        shutil.rmtree(folder, ignore_errors=True)
        _LIVE.discard(folder)


def remove_stale_folders(parent=None) -> list[Path]:
    """Remove this tool's temporary folders under `parent` (default: the system's) left by dead processes."""
    removed = []
    parent = parent or tempfile.gettempdir()
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        match = _PATTERN.match(entry.name)
        try:
            ours = entry.is_dir(follow_symlinks=False) and entry.stat(follow_symlinks=False).st_uid == os.getuid()
        except OSError:
            continue
        if match and ours and not process_alive(int(match[1])):
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(Path(entry.path))
    return removed


def new_temporary_folder(what: str) -> str:
    """A new folder `phd-cosim-<what>.<pid>.<random>`; the caller removes it (see temporary_folder)."""
    global _swept
    if not _swept:
        _swept = True
        remove_stale_folders()
    folder = tempfile.mkdtemp(prefix=f"phd-cosim-{what}.{os.getpid()}.")
    _LIVE.add(folder)
    return folder


@contextmanager
def temporary_folder(what: str) -> Iterator[str]:
    """A new temporary folder, removed with everything in it when the block ends, however it ends."""
    folder = new_temporary_folder(what)
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)
        _LIVE.discard(folder)


__all__ = ["new_temporary_folder", "remove_all", "remove_stale_folders", "temporary_folder"]
