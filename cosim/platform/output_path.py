"""Check where a result will be written before any run: a bad --out is refused in one line, not after the run."""
from __future__ import annotations

import os
from pathlib import Path

RESULT_SUFFIXES = (".csv", ".npz")
# cosim.platform.tool_files writes NAME through '.NAME.phd-cosim.<pid>.<8 hex>.part' beside it; pids have up to 7 digits
TEMPORARY_EXTRA = len(".") + len(".phd-cosim.") + 7 + len(".abcdef12.part")


class OutputPathError(ValueError):
    """The output cannot be written there; the message names the option, the path and what is allowed."""


def check_output_file(path, option: str = "--out", suffixes=RESULT_SUFFIXES, allow_stdout: bool = False) -> None:
    """`path` can be written as a result file: a known suffix (or '-' for stdout), not a folder, its folder exists
    and is writable, and its name and its temporary twin's fit the file system's name limit."""
    text = os.fspath(path)
    if allow_stdout and text == "-":
        return
    path = Path(text)
    where = f"{option} {text}"
    if path.exists() and not path.is_dir() and not path.is_file():
        return  # a device or FIFO (/dev/null, a pipe): written through, its name says nothing about the format
    suffix = path.suffix.lower()  # the format follows the name given, even through a symbolic link
    if path.is_symlink():
        path = Path(os.path.realpath(path))  # the link's target is what gets written
    if not text or text.endswith(os.sep):
        raise OutputPathError(f"{where}: is a folder name; give a file name ending in {' or '.join(suffixes)}")
    if path.is_dir():
        raise OutputPathError(f"{where}: is a folder; give a file name ending in {' or '.join(suffixes)}")
    if suffix not in suffixes:
        allowed = " or ".join(suffixes) + (" (or - for stdout)" if allow_stdout else "")
        found = repr(suffix) if suffix else "no extension"
        raise OutputPathError(f"{where}: {found} is not a known result format; use {allowed}")
    _check_folder(path.parent, where)
    limit = _name_max(path.parent)
    if len(path.name.encode()) + TEMPORARY_EXTRA > limit:
        raise OutputPathError(f"{where}: the file name is {len(path.name.encode())} bytes; with its temporary twin "
                              f"it must stay within {limit} bytes, so at most {limit - TEMPORARY_EXTRA}")


def check_output_folder(folder, option: str = "--out") -> None:
    """`folder` exists or can be created (its nearest existing parent is a writable folder)."""
    path = Path(os.fspath(folder))
    where = f"{option} {os.fspath(folder)}"
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"{where}: exists and is not a folder")
    existing = path
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    _check_folder(existing, where)


def _check_folder(folder: Path, where: str) -> None:
    folder = folder if str(folder) else Path(".")
    if not folder.exists():
        raise OutputPathError(f"{where}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise OutputPathError(f"{where}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputPathError(f"{where}: the folder {folder} is not writable")


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder if str(folder) else ".", "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        return 255
