"""Check where an output will be written before any work: a bad --out (or report path) is refused in one line,
not after the run. Every output: its folder exists and is writable, it is not a folder, and it is not the same
file as one of the command's inputs."""
from __future__ import annotations

import os
import re
import stat
from pathlib import Path

RESULT_SUFFIXES = (".csv", ".npz")
# cosim.platform.tool_files writes NAME through '.NAME.phd-cosim.<pid>.<8 hex>.part' beside it; pids have up to 7 digits
TEMPORARY_EXTRA = len(".") + len(".phd-cosim.") + 7 + len(".abcdef12.part")


class OutputPathError(ValueError):
    """The output cannot be written there; the message names the option, the path and what is allowed."""


def check_output_file(path, option: str = "--out", suffixes=RESULT_SUFFIXES, allow_stdout: bool = False,
                      inputs=(), what: str = "result", create_folder: bool = False) -> None:
    """`path` can be written as a `what` file: a known suffix (or '-' for stdout), not a folder, its folder exists
    (or, with `create_folder`, can be made) and is writable, its name and its temporary twin's fit the file
    system's name limit, and it is none of `inputs` (paths the command reads; None entries are ignored)."""
    text = os.fspath(path)
    if allow_stdout and text == "-":
        return
    path = Path(text)
    where = f"{option} {text}"
    _check_not_an_input(path, where, inputs)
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
        raise OutputPathError(f"{where}: {found} is not a known {what} format; use {allowed}")
    if create_folder and not path.parent.exists():
        check_output_folder(path.parent, option)
        return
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
    from cosim.platform.tool_files import part_name

    probe = part_name(folder / "probe")  # access() says yes to root and on some file systems (/proc): try it
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except OSError as error:
        raise OutputPathError(f"{where}: the folder {folder} is not writable ({error.strerror})") from None
    try:
        os.unlink(probe)
    except FileNotFoundError:  # another process's stale cleanup took it (it holds no lock): it was written
        pass


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder if str(folder) else ".", "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        return 255


# /dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N: one of this process's own open files
_OWN_FD = re.compile(r"^/proc/(?:self|thread-self|([0-9]+))/fd/([0-9]+)$")  # ASCII digits (\d matches any script's)
_NAMED_STREAMS = {"/dev/stdin": 0, "/dev/stdout": 1, "/dev/stderr": 2}


def own_stream(path) -> int | None:
    """The file descriptor `path` names when it is one of this process's open files (/dev/stdout, /dev/stderr,
    /dev/fd/N, /proc/self/fd/N), else None. Such a path is written through that descriptor, after what the
    command printed there, never replaced (its target may be a pipe, a terminal or the file stdout goes to)."""
    text = os.path.abspath(os.fspath(path))
    if text in _NAMED_STREAMS:
        return _NAMED_STREAMS[text]
    if text.startswith("/dev/fd/"):
        text = "/proc/self/fd/" + text[len("/dev/fd/"):]
    match = _OWN_FD.match(text)
    if match and (match[1] is None or int(match[1]) == os.getpid()):
        return int(match[2])
    return None


def check_report_file(path, option: str, inputs=(), others: dict | None = None) -> None:
    """`path` can take a report of any format: a file name (not empty: an unset variable such as
    $GITHUB_STEP_SUMMARY gives ""), not a folder, in a writable folder, none of `inputs`, and not the same file
    as another report (`others`: {option: path}); a device or FIFO (/dev/null, a pipe) and this process's own
    streams (/dev/stdout) are written through."""
    text = os.fspath(path)
    where = f"{option} {text!r}" if not text.strip() else f"{option} {text}"
    if not text.strip():
        raise OutputPathError(f"{where}: is empty (an unset variable such as $GITHUB_STEP_SUMMARY?); give a file "
                              f"name, or leave the option out")
    fd = own_stream(text)
    if fd is not None:
        if not _writable_fd(fd):
            raise OutputPathError(f"{where}: file descriptor {fd} of this process is not open for writing")
        return
    target = Path(os.path.realpath(text))
    if text.endswith(os.sep) or target.is_dir():
        raise OutputPathError(f"{where}: is a folder; give a file name")
    for other_option, other in (others or {}).items():
        if other and own_stream(other) is None and _same_path(target, Path(os.path.realpath(other))) and \
                not _special(target):
            raise OutputPathError(f"{where}: is also {other_option}'s file; give each report its own file")
    if _special(target):
        return  # a device, FIFO or socket: written through once
    _check_not_an_input(Path(text), where, inputs)
    _check_folder(target.parent, where)
    limit = _name_max(target.parent)
    if len(target.name.encode()) + TEMPORARY_EXTRA > limit:
        raise OutputPathError(f"{where}: the file name is {len(target.name.encode())} bytes; with its temporary "
                              f"twin it must stay within {limit} bytes, so at most {limit - TEMPORARY_EXTRA}")


def _special(target: Path) -> bool:
    try:
        mode = os.stat(target).st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _writable_fd(fd: int) -> bool:
    import fcntl

    try:
        return fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE in (os.O_WRONLY, os.O_RDWR)
    except OSError:
        return False


def _same_path(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a == b  # neither exists yet: the same name is the same file


def check_not_an_input(path, inputs, option: str = "--out") -> None:
    """Refuse `path` (as given to `option`) when it is one of `inputs`, once the command knows every file it reads
    (the FMUs a system file names, its CSV tables); '-' (stdout) is never an input."""
    text = os.fspath(path)
    if text == "-" or own_stream(text) is not None:
        return
    _check_not_an_input(Path(text), f"{option} {text}", inputs)


def _check_not_an_input(path: Path, where: str, inputs) -> None:
    """Refuse writing over a file the command reads (the same file by inode, through any link)."""
    if not path.exists() or _special(path):
        return  # a new file, or a device / FIFO, which is written through and replaces nothing
    for source in inputs:
        if source is None or os.fspath(source) in ("", "-"):
            continue
        try:
            same = os.path.samefile(path, source)
        except OSError:
            continue
        if same:
            raise OutputPathError(f"{where}: is the input {os.fspath(source)}; writing there would replace it")
