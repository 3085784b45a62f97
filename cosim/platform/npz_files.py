"""The one reader of .npz files (numpy's zip of arrays): the archive checked by safe_zip first (a result file
handed to `plot` is a zip from anyone), never unpickling."""
from __future__ import annotations

import numpy as np

from cosim.platform.safe_zip import check_archive_file


def open_npz(path, **options):
    """np.load of the .npz at `path` (a context manager) after check_archive_file; `options` go to np.load.
    Member names are column names here (read by name, never extracted), so they are not held to path rules."""
    check_archive_file(path, names_are_paths=False)
    return np.load(path, allow_pickle=False, **options)


__all__ = ["open_npz"]
