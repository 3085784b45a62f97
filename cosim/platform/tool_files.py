"""The files and folders this tool makes, and what dead processes of it left behind.

Output files are written the way users expect of a command-line tool, whatever the path names:

- `-` is standard output.
- A symbolic link is followed: its target is written (atomically, if it is a regular file or does not exist yet).
- A regular file (or a new one) is written to a temporary file beside it and renamed over it, so a crash never
  leaves a truncated file under the final name. A replaced file keeps its permissions; a new one gets those of
  the umask (0644 under umask 022), like any other tool's output.
- Anything else that exists (a character device such as /dev/null, a FIFO, a socket) is opened and written
  through, never replaced.

Temporaries are named `.<name>.phd-cosim.<pid>.<random>.part`. A process killed outright (SIGKILL) cannot remove
its own, so every write first removes the ones in its folder whose process is gone: they never pile up, and a
concurrent writer's temporary (its process alive) is never touched.

Temporary folders (extracted FMUs, SSP contents, build staging) are named
`phd-cosim-<what>.<pid>.<random>` in the system's temporary folder and removed on every exit that runs Python's
cleanup. A process killed outright (SIGKILL) cannot remove its own, so the first folder a process makes removes
those of this tool whose process is gone (and that belong to this user); a running process's are never touched.
"""
from __future__ import annotations

import atexit
import os
import re
import secrets
import shutil
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterator

STDOUT = "-"
_PART = re.compile(r"^\..+\.phd-cosim\.(\d+)\.[0-9a-f]{8}\.part$")


def process_alive(pid: int) -> bool:
    """Whether a process with this id runs (someone else's counts)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    except OverflowError:
        return False
    return True


def remove_stale_parts(folder) -> list[Path]:
    """Remove this tool's temporaries in `folder` left by processes that no longer run; returns them."""
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _PART.match(entry.name)
        if match and entry.is_file(follow_symlinks=False) and not process_alive(int(match[1])):
            try:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
            except OSError:
                pass
    return removed


def resolve_output(path) -> tuple[Path, bool]:
    """(the file to write, whether it is replaced atomically): symbolic links followed; False for an existing
    non-regular file (device, FIFO, socket), which is written through. A folder is refused (IsADirectoryError)."""
    target = Path(os.path.realpath(os.fspath(path)))
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return target, True
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(f"{path}: is a folder, not a file")
    return target, stat.S_ISREG(mode)


def part_name(target: Path) -> Path:
    return target.with_name(f".{target.name}.phd-cosim.{os.getpid()}.{secrets.token_hex(4)}.part")


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a path to write instead of `path` (see the module's rules; `-` is not allowed here); on success it
    becomes `path`, on any failure (an exception, SystemExit) it is removed."""
    if os.fspath(path) == STDOUT:
        raise ValueError("'-' (standard output) is only allowed for CSV results")
    target, atomic = resolve_output(path)
    if not atomic:
        yield target
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_parts(target.parent)
    try:
        keep_mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        keep_mode = None
    temporary = part_name(target)
    fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the kernel applies the umask
    try:
        try:
            if keep_mode is not None:
                os.fchmod(fd, keep_mode)
        finally:
            os.close(fd)  # closed exactly once, even when a signal's exception strikes here
        yield temporary
        with open(temporary, "rb") as written:  # on disk before it takes the name
            os.fsync(written.fileno())
        os.replace(temporary, target)
    finally:
        if os.path.lexists(temporary):
            os.remove(temporary)


@contextmanager
def output_file(path, mode: str = "w") -> Iterator[IO]:
    """An open file for `path` under the module's rules; `-` is standard output (text or binary by `mode`)."""
    if os.fspath(path) == STDOUT:
        stream = sys.stdout if "b" not in mode else sys.stdout.buffer
        yield stream
        stream.flush()
        return
    with atomic_path(path) as temporary, open(temporary, mode) as f:
        yield f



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


__all__ = ["STDOUT", "atomic_path", "new_temporary_folder", "output_file", "part_name", "remove_all",
           "remove_stale_folders", "remove_stale_parts", "resolve_output", "temporary_folder"]
