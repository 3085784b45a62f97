"""The one reader of .npz files (numpy's zip of arrays): the archive checked by safe_zip first (a result file
handed to `plot` is a zip from anyone), never unpickling, and each array's declared shape checked against the
bytes its member holds before numpy allocates it (a header may declare 10**10 rows over 1 kB of data)."""
from __future__ import annotations

import math

import numpy as np
from numpy.lib import format as npy_format

from cosim.platform.safe_zip import check_archive_file


class NpzError(ValueError):
    """An .npz member declares more data than it holds, or its .npy header is not readable; names the file."""


def open_npz(path, **options):
    """np.load of the .npz at `path` (a context manager) after check_archive_file; `options` go to np.load.
    Member names are column names here (read by name, never extracted), so they are not held to path rules."""
    check_archive_file(path, names_are_paths=False)
    return np.load(path, allow_pickle=False, **options)


def npz_array(data, name: str, where: str, max_header_size: int = 10000) -> np.ndarray:
    """The array `name` of the open .npz `data`, after its header's shape x item size [bytes] is checked against
    the member's uncompressed size (NpzError naming `where` if it declares more than the member holds)."""
    member = f"{name}.npy"
    try:
        size = data.zip.getinfo(member).file_size
        with data.zip.open(member) as f:
            version = npy_format.read_magic(f)
            read_header = npy_format.read_array_header_1_0 if version == (1, 0) else \
                npy_format.read_array_header_2_0  # 3.0 differs from 2.0 only in the names' encoding
            shape, _, dtype = read_header(f, max_header_size=max_header_size)
            header = f.tell()
    except KeyError:
        raise NpzError(f"{where}: has no array {name!r}") from None
    except (ValueError, OSError) as error:
        raise NpzError(f"{where}: {member}: not a readable .npy header: {' '.join(str(error).split())}") from None
    declared = math.prod(shape) * dtype.itemsize
    if declared > size - header:
        raise NpzError(f"{where}: {member} declares shape {shape} of {dtype.itemsize}-byte items ({declared} bytes) "
                       f"but holds {max(size - header, 0)} bytes")
    return data[name]


__all__ = ["NpzError", "npz_array", "open_npz"]
