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
its own, so every write first removes the ones in its folder that no live writer holds. Whether a writer lives is
told by a lock, never by the pid in the name (a pid means nothing in another PID namespace, a container sharing
the folder, or on another host of an NFS folder): the writer holds an exclusive flock on its temporary for its
whole life, the kernel drops it when the writer dies however it dies, and cleanup removes only a temporary whose
lock it takes itself.

Temporary folders (extracted FMUs, SSP contents, build staging, a sweep worker's FMUs) are named
`phd-cosim-<what>.<pid>.<random>` in the system's temporary folder, each with a lock file `<folder>.lock` beside
it that its process holds (flock) until it removes the folder; they are removed on every exit that runs Python's
cleanup. A process killed outright cannot remove its own, so the first folder a process makes removes those of
this tool (and this user) whose lock it can take; a running process's are never touched, whatever its pid. A
folder with no lock file beside it (an older version's) is left alone.
"""
from __future__ import annotations

import atexit
import fcntl
import os
import re
import shutil
import stat
import sys
import tempfile
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterator

from cosim.errors import PicklableError

STDOUT = "-"


class OutputWriteError(PicklableError, OSError):
    """Writing an output failed (a full disk, a quota, an I/O error): the message names the output, then the
    reason, in one line: '/dev/full: not written: No space left on device'."""

    def __init__(self, output, cause: OSError):
        super().__init__(cause.errno, cause.strerror or str(cause))
        self.output = os.fspath(output) if os.fspath(output) != STDOUT else "standard output"

    def __str__(self) -> str:
        return f"{self.output}: not written: {self.strerror}"


@contextmanager
def _naming_the_output(output) -> Iterator[None]:
    """An OSError while `output` is written becomes an OutputWriteError that names it."""
    try:
        yield
    except OutputWriteError:
        raise
    except (FileNotFoundError, IsADirectoryError, PermissionError, BrokenPipeError):
        raise  # raised with their own file name; a reader gone is its own exit (cosim.cli.program.main)
    except OSError as error:
        raise OutputWriteError(output, error) from error


_PART = re.compile(r"^\..+\.phd-cosim\.([0-9]+)\.[0-9a-f]{8}\.part$")


def _take_lock(path) -> int | None:
    """A descriptor of `path` holding its exclusive flock, or None when a live process holds it (or `path` cannot
    be opened: gone, a symbolic link, not readable)."""
    fd = None
    for mode in (os.O_RDWR, os.O_RDONLY):  # NFS maps flock to byte-range locks: an exclusive one needs write access
        try:
            fd = os.open(path, mode | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
            break
        except OSError:
            continue
    if fd is None:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def _same_file(fd: int, path) -> bool:
    """Whether `path` still names the file open as `fd` (not removed or replaced since)."""
    try:
        held, named = os.fstat(fd), os.lstat(path)
    except OSError:
        return False
    return (held.st_dev, held.st_ino) == (named.st_dev, named.st_ino)


def _new_locked(make_name, mode: int = 0o666) -> tuple[str, int]:
    """(path, descriptor holding its flock) of a new file named by make_name(): created exclusively, locked, and
    checked to be still in place (a cleaner may have removed it between creation and lock: then another name)."""
    for _ in range(100):
        path = os.fspath(make_name())
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, mode)
        except FileExistsError:
            continue
        fcntl.flock(fd, fcntl.LOCK_EX)
        if _same_file(fd, path):
            return path, fd
        os.close(fd)
    raise FileExistsError(f"{make_name()}: no free temporary name after 100 tries")


def remove_stale_parts(folder) -> list[Path]:
    """Remove this tool's temporaries in `folder` that no live writer holds (see the module); returns them."""
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not (_PART.match(entry.name) and entry.is_file(follow_symlinks=False)):
            continue
        fd = _take_lock(entry.path)
        if fd is None:
            continue  # a live writer's (or not ours to open)
        try:
            if _same_file(fd, entry.path):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


_OWN_PARTS: set[str] = set()  # this process's temporaries not yet renamed or removed
# Held while a temporary is created and registered, and by the hard stop's cleanup (which runs on the signal
# watcher's thread while the main thread goes on): a temporary is either registered before the cleanup reads
# _OWN_PARTS, or never created (once the cleanup began, no new one is made: the process is about to exit).
_OWN_PARTS_LOCK = threading.Lock()
_CLEANED_UP = threading.Event()
_CLEANUP_WAIT = 2.0  # [s] the longest the cleanup waits for a creation in progress (it takes microseconds)


def _new_own_part(target: Path) -> tuple[str, int]:
    """(path, locked descriptor) of a new temporary for `target`, registered in _OWN_PARTS as it is created."""
    with _OWN_PARTS_LOCK:
        if not _CLEANED_UP.is_set():
            temporary, fd = _new_locked(lambda: part_name(target))  # locked for its life: no cleanup takes it
            _OWN_PARTS.add(temporary)
            return temporary, fd
    threading.Event().wait()  # a hard stop is exiting the process (os._exit): create nothing more
    raise AssertionError("unreachable")


def remove_own_parts() -> None:
    """Remove this process's temporaries (a hard stop's cleanup: the process exits at once after); a temporary
    being created meanwhile is waited for (up to _CLEANUP_WAIT), and none is created after."""
    locked = _OWN_PARTS_LOCK.acquire(timeout=_CLEANUP_WAIT)
    try:
        _CLEANED_UP.set()
        for path in list(_OWN_PARTS):
            try:
                os.remove(path)
            except OSError:
                pass
            _OWN_PARTS.discard(path)
    finally:
        if locked:
            _OWN_PARTS_LOCK.release()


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
    return target.with_name(f".{target.name}.phd-cosim.{os.getpid()}.{os.urandom(4).hex()}.part")


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a path to write instead of `path` (see the module's rules; `-` is not allowed here); on success it
    becomes `path`, on any failure (an exception, SystemExit) it is removed."""
    if os.fspath(path) == STDOUT:
        raise ValueError("'-' (standard output) is only allowed for CSV results")
    target, atomic = resolve_output(path)
    if not atomic:
        with _naming_the_output(path):
            yield target
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_parts(target.parent)
    try:
        keep_mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        keep_mode = None
    temporary, fd = _new_own_part(target)
    try:
        if keep_mode is not None:
            os.fchmod(fd, keep_mode)
        with _naming_the_output(path):
            yield Path(temporary)
            os.fsync(fd)  # on disk before it takes the name
        os.replace(temporary, target)
    finally:
        try:
            if _same_file(fd, temporary):
                os.remove(temporary)
        finally:
            _OWN_PARTS.discard(temporary)  # after its removal: a hard stop meanwhile still finds it
            os.close(fd)  # the lock goes with it


@contextmanager
def output_file(path, mode: str = "w") -> Iterator[IO]:
    """An open file for `path` under the module's rules; `-` is standard output (text or binary by `mode`)."""
    if os.fspath(path) == STDOUT:
        stream = sys.stdout if "b" not in mode else sys.stdout.buffer
        with _naming_the_output(STDOUT):
            yield stream
            stream.flush()
        return
    with atomic_path(path) as temporary, open(temporary, mode) as f:
        yield f



_PATTERN = re.compile(r"^phd-cosim-[a-z]+\.([0-9]+)\.[A-Za-z0-9_]+$")
_LOCK = ".lock"  # suffix of the lock file beside each temporary folder
_swept = False
_LIVE: dict[str, tuple[int, int]] = {}  # this process's folders not yet removed -> (lock descriptor, owner pid)


def remove_temporary_folder(folder) -> None:
    """Remove a folder new_temporary_folder made, with everything in it, then its lock file (if this process made
    it: a forked child never removes its parent's)."""
    folder = os.fspath(folder)
    fd, owner = _LIVE.get(folder, (None, None))
    if owner is not None and owner != os.getpid():
        return
    shutil.rmtree(folder, ignore_errors=True)
    if fd is not None:
        _LIVE.pop(folder, None)
        try:
            if _same_file(fd, folder + _LOCK):
                os.unlink(folder + _LOCK)
        except OSError:
            pass
        finally:
            os.close(fd)


@atexit.register
def remove_all() -> None:
    """Remove every folder this process made and still has: the last guard when a signal's exception (SIGTERM,
    Ctrl-C) struck between making a folder and the block that removes it, or in the middle of removing it."""
    for folder in list(_LIVE):
        remove_temporary_folder(folder)


def remove_stale_folders(parent=None) -> list[Path]:
    """Remove this tool's temporary folders under `parent` (default: the system's) that no live process holds
    (their lock file beside them can be locked), and lock files left without their folder."""
    removed = []
    parent = parent or tempfile.gettempdir()
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        lock_only = entry.name.endswith(_LOCK)
        if not _PATTERN.match(entry.name[:-len(_LOCK)] if lock_only else entry.name):
            continue
        folder = entry.path[:-len(_LOCK)] if lock_only else entry.path
        if lock_only and os.path.lexists(folder):
            continue  # judged with its folder
        try:
            kind_ok = entry.is_file(follow_symlinks=False) if lock_only else entry.is_dir(follow_symlinks=False)
            if not kind_ok or entry.stat(follow_symlinks=False).st_uid != os.getuid():
                continue
        except OSError:
            continue
        fd = _take_lock(folder + _LOCK)
        if fd is None:
            continue  # held by a live process (whatever its pid), or no lock file: not ours to judge
        try:
            if not lock_only:
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(Path(folder))
            if _same_file(fd, folder + _LOCK):
                os.unlink(folder + _LOCK)
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


def new_temporary_folder(what: str) -> str:
    """A new private (0700) folder `phd-cosim-<what>.<pid>.<random>`, its lock held by this process until
    remove_temporary_folder (or the exit) removes it; the caller removes it (see temporary_folder)."""
    global _swept
    if not _swept:
        _swept = True
        remove_stale_folders()
    parent = tempfile.gettempdir()
    for _ in range(100):
        lock, fd = _new_locked(lambda: os.path.join(parent, f"phd-cosim-{what}.{os.getpid()}."
                                                            f"{os.urandom(6).hex()}{_LOCK}"), 0o600)
        folder = lock[:-len(_LOCK)]
        try:
            os.mkdir(folder, 0o700)
        except FileExistsError:  # a folder of that name without its lock: not ours, another name
            os.unlink(lock)
            os.close(fd)
            continue
        _LIVE[folder] = (fd, os.getpid())
        return folder
    raise FileExistsError(f"{parent}: no free temporary folder name for {what!r} after 100 tries")


@contextmanager
def temporary_folder(what: str) -> Iterator[str]:
    """A new temporary folder, removed with everything in it when the block ends, however it ends."""
    folder = new_temporary_folder(what)
    try:
        yield folder
    finally:
        remove_temporary_folder(folder)


__all__ = ["STDOUT", "atomic_path", "new_temporary_folder", "output_file", "part_name", "remove_all",
           "remove_own_parts", "remove_stale_folders", "remove_stale_parts", "remove_temporary_folder",
           "resolve_output", "temporary_folder"]
