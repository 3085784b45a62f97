"""Where numba keeps this package's compiled kernel: the user's cache folder, not beside the installed package (where
`pip uninstall` would leave the files behind, and where a shared install is not the user's to write).

Folder: $NUMBA_CACHE_DIR when the user set it (numba's own setting, left to numba); else $XDG_CACHE_HOME/phd-cosim/numba
(an absolute XDG_CACHE_HOME only, as the XDG spec says), else ~/.cache/phd-cosim/numba. numba's cache index is a
pickle that this process loads, so the folder is used only when it and its phd-cosim parent are real folders (no
symbolic link) of this user that no one else may write to (created 0700); otherwise numba's default places apply,
as if this module did not exist. Only this package's kernels are placed there: numba's setting is changed while
they are decorated (numba picks a function's cache folder then) and restored after, so a user's own numba
functions in the same process keep their caches where they were."""
from __future__ import annotations

import functools
import os
import stat
from contextlib import contextmanager
from pathlib import Path

SUBFOLDER = "numba"


def kernel_cache_folder() -> Path | None:
    """This user's folder for the kernels' cache (not checked or created), or None when NUMBA_CACHE_DIR is set."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        base = os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "phd-cosim" / SUBFOLDER


def _private(path: Path) -> bool:
    """Whether path is a real folder (not a link) of this user that no one else may write to."""
    try:
        info = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid() and not info.st_mode & 0o022


def usable_kernel_cache_folder() -> Path | None:
    """kernel_cache_folder(), created 0700 where missing, when it and its parent are private folders; else None."""
    folder = kernel_cache_folder()
    if folder is None:
        return None
    for path in (folder.parent, folder):
        try:
            os.makedirs(path.parent, exist_ok=True)
            os.mkdir(path, 0o700)
        except FileExistsError:
            pass
        except OSError:
            return None
        if not _private(path):
            return None
    return folder


@contextmanager
def kernel_cache_dir():
    """numba's CACHE_DIR set to usable_kernel_cache_folder() inside the block (unchanged when that is None)."""
    from numba.core import config

    folder = usable_kernel_cache_folder()
    if folder is None:
        yield None
        return
    previous = config.CACHE_DIR
    config.CACHE_DIR = str(folder)
    try:
        yield folder
    finally:
        config.CACHE_DIR = previous


def in_user_cache(njit):
    """numba's njit whose cached functions keep their files in usable_kernel_cache_folder(): njit(**options)(f) is
    decorated inside kernel_cache_dir()."""
    @functools.wraps(njit)
    def cached_njit(*args, **options):
        if args and callable(args[0]):  # @njit without parentheses
            return cached_njit(**options)(args[0])
        decorator = njit(*args, **options)

        def decorate(function):
            with kernel_cache_dir():
                return decorator(function)

        return decorate

    return cached_njit
