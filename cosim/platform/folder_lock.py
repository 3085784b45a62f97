"""One writer per output folder: a sweep, paper, run or check holds an exclusive flock on `<folder>/.phd-cosim.lock`
for as long as it writes there, so a second one given the same folder is refused in one line before any work,
instead of deleting or mixing the first one's files.

A lock, not a pid file: the kernel drops it when its holder dies however it dies (SIGKILL included), and it works
between PID namespaces (containers sharing the folder) and, on NFS, between hosts (Linux maps flock to the
server's byte-range locks). The lock file names its holder (command, pid, host) for the refusal's message only.
The holder removes the lock file when it is done (and the folders it made, if it left nothing else in them); a
waiter that opened the old file then finds it gone and tries again, so two holders never coexist.
"""
from __future__ import annotations

import fcntl
import os
import socket
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

LOCK_NAME = ".phd-cosim.lock"
_HELD: dict[str, int] = {}  # folders this process holds (real path) -> nesting depth: a sweep run by `run` is one


class FolderInUseError(ValueError):
    """Another process of this tool writes into the folder (exit 2: bad input, the user picks another folder)."""


def _same_file(fd: int, path: Path) -> bool:
    try:
        held, named = os.fstat(fd), os.lstat(path)
    except OSError:
        return False
    return (held.st_dev, held.st_ino) == (named.st_dev, named.st_ino)


def _holder(path: Path) -> str:
    try:
        with open(path, errors="replace") as f:
            text = " ".join(f.read(200).split())
    except OSError:
        text = ""
    return f" ({text})" if text else ""


def _lock(path: Path, what: str, option: str) -> int:
    """A descriptor of `path` holding its flock (the file created if needed); FolderInUseError if held."""
    for _ in range(100):
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise FolderInUseError(
                f"{option} {path.parent}: another phd-cosim process is writing into this folder{_holder(path)}; "
                f"wait until it ends or give this {what} another {option}") from None
        except OSError:
            os.close(fd)
            raise
        if _same_file(fd, path):
            os.ftruncate(fd, 0)
            os.write(fd, f"{what}, pid {os.getpid()} on {socket.gethostname()}\n".encode())
            return fd
        os.close(fd)  # its holder removed the file as we opened it: take the new one
    raise FolderInUseError(f"{option} {path.parent}: its lock file {LOCK_NAME} keeps changing; another process "
                           f"is using the folder")


@contextmanager
def hold_output_folder(folder, what: str, option: str = "--out") -> Iterator[Path]:
    """Hold `folder` (created if missing) for the block: FolderInUseError (one line naming the folder and its
    holder) when another process holds it. Nested holds by this process are one hold. Yields the folder."""
    folder = Path(folder)
    created = []  # the folders made for the hold, deepest first: removed after it if left empty
    missing = folder
    while not missing.exists() and missing.parent != missing:
        created.append(missing)
        missing = missing.parent
    folder.mkdir(parents=True, exist_ok=True)
    key = os.path.realpath(folder)
    if key in _HELD:
        _HELD[key] += 1
        try:
            yield folder
        finally:
            _HELD[key] -= 1
        return
    path = folder / LOCK_NAME
    try:
        fd = _lock(path, what, option)
    except BaseException:
        _remove_if_empty(created)
        raise
    _HELD[key] = 1
    try:
        yield folder
    finally:
        del _HELD[key]
        try:
            if _same_file(fd, path):
                os.unlink(path)  # while held: a waiter that opened it sees it gone and retries
            _remove_if_empty(created)
        finally:
            os.close(fd)


def _remove_if_empty(folders: list[Path]) -> None:
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


__all__ = ["FolderInUseError", "LOCK_NAME", "hold_output_folder"]
