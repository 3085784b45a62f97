"""Reading a user's input file at a bounded cost: it must be a regular file or a pipe (not a device, a folder or
a socket: `/dev/zero` never ends), and it is read in chunks up to a size limit, so a 300 MB or endless file is
refused in one line naming it instead of filling memory."""
from __future__ import annotations

import os
import stat

CHUNK = 1 << 20  # bytes read at a time


def what_it_is(mode: int) -> str:
    """A person's word for a file that is not a regular file, from its st_mode."""
    for test, word in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"), (stat.S_ISFIFO, "a pipe")):
        if test(mode):
            return word
    return "not a regular file"


def regular_file_problem(path, allow_pipe: bool = False) -> str | None:
    """None when `path` (links followed) is a regular file (or a pipe, if allowed); else what is wrong, e.g.
    "does not exist", "is a character device (/dev/zero), not a file"."""
    if str(path) == "":
        return "is an empty path, not a file"
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        if os.path.islink(path):
            return f"is a symbolic link to {os.readlink(path)}, which does not exist"
        return "does not exist"
    except OSError as error:
        return f"cannot be read: {error.strerror or error}"
    if stat.S_ISREG(mode) or (allow_pipe and stat.S_ISFIFO(mode)):
        return None
    target = f" ({os.path.realpath(path)})" if os.path.islink(path) else ""
    return f"is {what_it_is(mode)}{target}, not a file"


def read_bounded_bytes(path, max_bytes: int, where: str | None = None, kind: str = "file",
                       limit_hint: str = "") -> bytes:
    """The bytes of the regular file (or pipe) at `path`, read in CHUNK pieces; ValueError naming `where` when it is
    not a file, cannot be read or holds more than `max_bytes` bytes (`limit_hint` says how to raise the limit)."""
    where = where or str(path)
    problem = regular_file_problem(path, allow_pipe=True)
    if problem:
        raise ValueError(f"{where}: {problem}")
    hint = f" ({limit_hint})" if limit_hint else ""
    too_large = f"{where}: more than {max_bytes / 10 ** 6:g} MB, the limit for a {kind}{hint}"
    try:
        with open(path, "rb") as f:
            st = os.fstat(f.fileno())
            if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):  # replaced since the check
                raise ValueError(f"{where}: is {what_it_is(st.st_mode)}, not a file")
            if stat.S_ISREG(st.st_mode) and st.st_size > max_bytes:
                raise ValueError(too_large)
            chunks, total = [], 0
            while True:
                chunk = f.read(min(CHUNK, max_bytes + 1 - total))
                if not chunk:
                    break
                chunks.append(chunk)
                total += len(chunk)
                if total > max_bytes:
                    raise ValueError(too_large)
    except OSError as error:
        raise ValueError(f"{where}: cannot be read: {error.strerror or error}") from None
    return b"".join(chunks)


def size_limit_from_environment(variable: str, default_mb: float) -> int:
    """The limit in bytes from the environment variable `variable` [MB = 10**6 bytes], or `default_mb`;
    ValueError naming the variable when it is not a positive number."""
    from cosim.platform.number_text import number_from_text

    text = os.environ.get(variable)
    if text is None or not text.strip():
        return int(default_mb * 10 ** 6)
    try:
        number = number_from_text(text)
    except ValueError:
        number = -1.0
    if not 0 < number < 10 ** 9:
        raise ValueError(f"environment variable {variable}={text!r}: expected a positive number of MB")
    return int(number * 10 ** 6)


__all__ = ["read_bounded_bytes", "regular_file_problem", "size_limit_from_environment", "what_it_is"]
