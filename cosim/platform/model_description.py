"""The one reader of FMU model descriptions: the archive checked (safe_zip), modelDescription.xml read with a size
cap and parsed within the XML limits (safe_xml), and only then handed to fmpy, which builds its objects from that
text alone. Cached while the file is unchanged (path, size, mtime), so a sweep parses each FMU once."""
from __future__ import annotations

import io
import os
import zipfile
import zlib
from pathlib import Path

from cosim.platform.fmi3_description_checks import DescriptionProblem, check_fmi3_description
from cosim.platform.safe_xml import XmlError, check_xml, check_xml_size, parse_xml
from cosim.platform.safe_zip import ArchiveError, open_archive, read_member

MEMBER = "modelDescription.xml"


class ModelDescriptionError(ValueError):
    """An FMU's model description cannot be read or is refused; the message names the file and the problem."""


def model_description_xml(fmu) -> bytes:
    """The text of the FMU's modelDescription.xml, checked against the archive and XML limits."""
    where = str(fmu)
    try:
        with open_archive(fmu) as archive:
            try:
                info = archive.getinfo(MEMBER)
            except KeyError:
                raise ModelDescriptionError(f"{where}: the archive has no {MEMBER}") from None
            check_xml_size(info.file_size, f"{where}: {MEMBER}")
            with archive.open(info) as stream:  # checked as it inflates: a refused text is never held whole
                check_xml(stream, f"{where}: {MEMBER}")
            data = read_member(archive, MEMBER, where)  # bounded by the size checked above
    except (ArchiveError, XmlError) as error:
        raise ModelDescriptionError(str(error)) from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, RuntimeError, NotImplementedError) as error:
        raise ModelDescriptionError(f"{where}: member '{MEMBER}' cannot be read: {error}") from None  # bad CRC...
    return data


_CACHE: dict[tuple, tuple] = {}  # (path, size, mtime) -> (ModelDescription, validated): the last CACHED files
CACHED = 64


def _read(path: str, size: int, mtime_ns: int, validate: bool):
    key = (path, size, mtime_ns)
    if key in _CACHE and (_CACHE[key][1] or not validate):  # a validated description also serves validate=False
        return _CACHE[key][0]
    md = _parse(path, validate)
    _CACHE.pop(key, None)
    _CACHE[key] = (md, validate)
    while len(_CACHE) > CACHED:
        del _CACHE[next(iter(_CACHE))]
    return md


def _parse(path: str, validate: bool):
    from fmpy import read_model_description as fmpy_read  # the only call of it: through this module's checks

    data = model_description_xml(path)
    _check_references(path, data)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as copy:  # fmpy reads the checked text, not the file
        copy.writestr(MEMBER, data)
    buffer.seek(0)
    try:
        return fmpy_read(buffer, validate=validate)
    except KeyError as error:  # a reference check_fmi3_description does not cover (e.g. FMI 2.0's)
        raise ModelDescriptionError(f"{path}: has no valid {MEMBER}: it refers to {error} (as a valueReference or "
                                    "index), which no variable has") from None
    except Exception as error:  # noqa: BLE001 - fmpy raises many kinds for a bad description
        raise ModelDescriptionError(f"{path}: has no valid {MEMBER}: {' '.join(str(error).split())}") from None


def _check_references(path: str, data: bytes) -> None:
    """FMI 3.0: the variables' valueReferences and what refers to them (cosim.platform.fmi3_description_checks),
    before fmpy (which raises a bare KeyError or accepts them) reads the text."""
    try:
        root = parse_xml(data, f"{path}: {MEMBER}")
    except XmlError as error:
        raise ModelDescriptionError(str(error)) from None
    except SyntaxError:  # lxml's XMLSyntaxError: fmpy names it below
        return
    if root.get("fmiVersion") != "3.0":
        return
    try:
        check_fmi3_description(root, f"{path}: {MEMBER}")
    except DescriptionProblem as error:
        raise ModelDescriptionError(str(error)) from None


def read_model_description(fmu, validate: bool = True):
    """fmpy's ModelDescription of the FMU file `fmu` (validated against the FMI schema unless `validate` is
    False); ModelDescriptionError names the file and what is wrong. The object is shared: do not change it."""
    path = Path(fmu)
    try:
        info = os.stat(path)
    except OSError as error:
        raise ModelDescriptionError(f"{path}: cannot be read: {error.strerror or error}") from None
    return _read(str(path.resolve()), info.st_size, info.st_mtime_ns, validate)


__all__ = ["ModelDescriptionError", "model_description_xml", "read_model_description"]
