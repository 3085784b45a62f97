"""Open zip archives from others (SSP files, FMUs) without letting them write, read or fill anything outside
their own place.

`check_archive` refuses, from the central directory alone and before any member is read: too many members, more
uncompressed bytes than the limit, a member that claims a compression ratio no real FMU or SSP has (a zip bomb),
member names that could leave the extraction folder (absolute, `..`, backslashes, drive letters, NUL), symbolic
links and duplicate names. Reading and extracting then count the bytes actually inflated, so an archive whose
headers lie is stopped at its declared size too.

Limits (defaults below) are raised by environment variables:

    PHD_COSIM_ARCHIVE_MAX_MB       total uncompressed size of one archive [MB = 10**6 bytes]   (default 1000)
    PHD_COSIM_ARCHIVE_MAX_MEMBERS  members of one archive                                     (default 10000)
    PHD_COSIM_ARCHIVE_MAX_RATIO    uncompressed / compressed size of a member over 1 MB        (default 200)
"""
from __future__ import annotations

import os
import posixpath
import re
import stat
import zipfile
import zlib
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote

from cosim.platform.number_text import plain_text
from cosim.platform.tool_files import new_temporary_folder

CHUNK = 1 << 20  # bytes read at a time while inflating
# what inflating a damaged member raises: bad CRC or header, truncated data, corrupt deflate data, encryption
_DAMAGED = (zipfile.BadZipFile, EOFError, NotImplementedError, RuntimeError, zlib.error)
RATIO_FLOOR = 10 ** 6  # members smaller than this [bytes] are not ratio-checked (tiny XML compresses well)


class ArchiveError(ValueError):
    """An archive (or a name inside it) is refused; the message names the archive and the member or limit."""


@dataclass(frozen=True)
class ArchiveLimits:
    """What one archive may unpack to; `from_environment()` reads the PHD_COSIM_ARCHIVE_* variables."""

    max_bytes: int = 1000 * 10 ** 6
    max_members: int = 10_000
    max_ratio: float = 200.0

    @classmethod
    def from_environment(cls) -> "ArchiveLimits":
        values = {}
        for field, variable, kind in (("max_bytes", "PHD_COSIM_ARCHIVE_MAX_MB", float),
                                      ("max_members", "PHD_COSIM_ARCHIVE_MAX_MEMBERS", int),
                                      ("max_ratio", "PHD_COSIM_ARCHIVE_MAX_RATIO", float)):
            text = os.environ.get(variable)
            if text is None or not text.strip():
                continue
            try:
                number = kind(plain_text(text))
            except ValueError:
                number = -1
            if not number > 0:
                raise ArchiveError(f"environment variable {variable}={text!r}: expected a positive "
                                   f"{'integer' if kind is int else 'number'}")
            values[field] = int(number * 10 ** 6) if field == "max_bytes" else number
        return cls(**values)


def _hint(variable: str) -> str:
    return f"set {variable} to raise the limit if you trust this file"


def _megabytes(n: int) -> str:
    return f"{n / 10 ** 6:.1f} MB"


_DRIVE_OR_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")


def _bad_name_reason(name: str) -> str | None:
    """Why `name` (an archive member or a reference to one) could leave its folder, or None when it cannot."""
    if not name:
        return "it is empty"
    if "\x00" in name:
        return "it contains a NUL character"
    if "\\" in name:
        return "it contains a backslash"
    if name.startswith("/"):
        return "it is absolute"
    if _DRIVE_OR_SCHEME.match(name):
        return "it starts with a drive letter or URI scheme"
    if ".." in name.split("/"):
        return "it contains '..'"
    return None


def check_archive(archive: zipfile.ZipFile, where: str, limits: ArchiveLimits | None = None,
                  names_are_paths: bool = True) -> None:
    """Refuse `archive` (opened from the file `where`) by its central directory, before anything is inflated.
    names_are_paths=False for archives whose members are only ever read by name, never extracted (.npz: a
    column's name may hold a backslash); the size, count, ratio, link and duplicate limits hold either way."""
    limits = limits or ArchiveLimits.from_environment()
    infos = archive.infolist()
    if len(infos) > limits.max_members:
        raise ArchiveError(f"{where}: the archive has {len(infos)} members, more than the limit of "
                           f"{limits.max_members} ({_hint('PHD_COSIM_ARCHIVE_MAX_MEMBERS')})")
    seen, total = set(), 0
    for info in infos:
        name = info.filename
        reason = _bad_name_reason(name) if names_are_paths else ("it is empty" if not name else None)
        if reason:
            raise ArchiveError(f"{where}: member {name!r} is refused: {reason}")
        if stat.S_ISLNK(info.external_attr >> 16):
            raise ArchiveError(f"{where}: member {name!r} is a symbolic link, which archives may not hold")
        key = name.rstrip("/")
        if key in seen:
            raise ArchiveError(f"{where}: member {name!r} appears twice in the archive")
        seen.add(key)
        total += info.file_size
        if info.file_size > RATIO_FLOOR and info.file_size > limits.max_ratio * max(info.compress_size, 1):
            raise ArchiveError(f"{where}: member {name!r} unpacks {info.file_size / max(info.compress_size, 1):.0f}"
                               f" times its compressed size, more than the limit of {limits.max_ratio:g} (a zip "
                               f"bomb?; {_hint('PHD_COSIM_ARCHIVE_MAX_RATIO')})")
        if total > limits.max_bytes:
            raise ArchiveError(f"{where}: the archive unpacks to more than {_megabytes(limits.max_bytes)} (at member "
                               f"{name!r}), the limit ({_hint('PHD_COSIM_ARCHIVE_MAX_MB')})")


def member_name(reference: str, members, where: str, what: str) -> str:
    """The archive member a reference found in a file (an SSD `source`, a ParameterBinding `source`) names:
    normalised (`./a//b` -> `a/b`, percent escapes decoded), refused when it could leave the archive, and checked
    to be a member. `what` says where the reference came from, for the message."""
    if not isinstance(reference, str):
        raise ArchiveError(f"{where}: {what}: no file name given")
    candidates = [reference] + ([unquote(reference)] if "%" in reference else [])
    for candidate in candidates:
        reason = _bad_name_reason(candidate)
        if reason:
            raise ArchiveError(f"{where}: {what} {reference!r} is refused: {reason}; it must name a file inside "
                               "the archive")
    members = set(members)
    for candidate in candidates:
        normal = posixpath.normpath(candidate)
        if normal in members:
            return normal
    raise ArchiveError(f"{where}: {what} {reference!r}: the archive has no {posixpath.normpath(reference)}")


def _stream(archive: zipfile.ZipFile, info: zipfile.ZipInfo, sink, where: str) -> None:
    """Inflate `info` into `sink` (a callable taking bytes), never more than its declared size."""
    written = 0
    with archive.open(info) as source:
        while chunk := source.read(CHUNK):
            written += len(chunk)
            if written > info.file_size:
                raise ArchiveError(f"{where}: member {info.filename!r} inflates to more than the "
                                   f"{info.file_size} bytes its header declares")
            sink(chunk)


def read_member(archive: zipfile.ZipFile, name: str, where: str) -> bytes:
    """A member's bytes (call check_archive first: it bounds their size)."""
    try:
        info = archive.getinfo(name)
    except KeyError:
        raise ArchiveError(f"{where}: the archive has no {name}") from None
    parts: list[bytes] = []
    try:
        _stream(archive, info, parts.append, where)
    except (*_DAMAGED, OSError) as error:
        raise ArchiveError(f"{where}: member {name!r} cannot be read: {error}") from None
    return b"".join(parts)


def extract_member(archive: zipfile.ZipFile, name: str, target: Path, where: str) -> Path:
    """Write member `name` to the new file `target` (never replaces one), streaming with a size cap."""
    info = archive.getinfo(name)
    try:
        with open(target, "xb") as f:
            _stream(archive, info, f.write, where)
    except (*_DAMAGED, ArchiveError) as error:
        target.unlink(missing_ok=True)
        if isinstance(error, ArchiveError):
            raise
        raise ArchiveError(f"{where}: member {name!r} cannot be read: {error}") from None
    return target


def check_archive_file(path, limits: ArchiveLimits | None = None, where: str | None = None,
                       inflate: bool = False, names_are_paths: bool = True) -> None:
    """check_archive on the zip file at `path` (named `where` in messages, default its path); with `inflate`,
    also inflate every member once (nothing kept) so that a lying header or a bad CRC is found now."""
    where = where or str(path)
    with open_archive(path, where, limits, names_are_paths) as archive:
        for info in archive.infolist() if inflate else ():
            try:
                _stream(archive, info, lambda chunk: None, where)
            except (*_DAMAGED, OSError) as error:
                raise ArchiveError(f"{where}: member {info.filename!r} cannot be read: {error}") from None


@contextmanager
def open_archive(path, where: str | None = None, limits: ArchiveLimits | None = None,
                 names_are_paths: bool = True):
    """The zip file at `path` opened for reading, after check_archive (ArchiveError when it is not a zip archive
    or is refused): every reader of an archive from others goes through here."""
    where = where or str(path)
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, EOFError, ValueError, zipfile.BadZipFile) as error:
        raise ArchiveError(f"{where}: cannot be read as a zip archive: {' '.join(str(error).split())}") from None
    with archive:
        check_archive(archive, where, limits, names_are_paths)
        yield archive


def extract_archive(path, folder=None, limits: ArchiveLimits | None = None) -> str:
    """Every member of the zip file `path` under `folder` (default: a new temporary folder), after check_archive;
    returns the folder. Nothing is written outside it."""
    where = str(path)
    folder = Path(folder or new_temporary_folder("fmu"))
    root = folder.resolve()
    with open_archive(path, where, limits) as archive:
        for info in archive.infolist():
            target = (root / info.filename).resolve()
            if not target.is_relative_to(root):  # cannot happen after check_archive; kept as the last guard
                raise ArchiveError(f"{where}: member {info.filename!r} would leave the extraction folder")
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            extract_member(archive, info.filename, target, where)
            mode = (info.external_attr >> 16) & 0o777
            if mode:
                os.chmod(target, mode & 0o755)  # keep the binaries' execute bit, never setuid or group-write
    return str(folder)


__all__ = ["ArchiveError", "ArchiveLimits", "check_archive", "check_archive_file", "extract_archive",
           "extract_member", "member_name", "open_archive",
           "read_member"]
