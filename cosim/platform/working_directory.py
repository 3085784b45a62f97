"""The host's working directory, kept where it was while FMU code runs: an FMU that chdir()s (some tools' FMUs do,
e.g. into their resources in fmi2Instantiate) must not move where the host reads and writes.

A KeptDirectory notes the working directory when it is made (before an FMU is instantiated, or a run starts; the
CLI has made every path the user gave absolute before that, cosim.cli.options.absolute_paths); `restore(what)` after
an FMU call puts the process back there when the call moved it, and warns once per call site
(WorkingDirectoryWarning) naming what moved it and where to. A check costs one getcwd (~0.3 us).
"""
from __future__ import annotations

import os
import warnings


class WorkingDirectoryWarning(UserWarning):
    """An FMU changed the process's working directory; it was put back."""


_PYTHONS_FORMAT = warnings.formatwarning


def _one_line(message, category, filename, lineno, line=None) -> str:
    """This module's warnings as one line (also in worker processes, which the CLI's formatting does not reach)."""
    if isinstance(category, type) and issubclass(category, WorkingDirectoryWarning):
        return f"phd-cosim: warning: {' '.join(str(message).split())}\n"
    return _PYTHONS_FORMAT(message, category, filename, lineno, line)


warnings.formatwarning = _one_line
_WARNED: set[str] = set()  # call sites already reported (one warning each per process)


def _cwd() -> str | None:
    try:
        return os.getcwd()
    except OSError:  # the folder was removed under the process
        return None


class KeptDirectory:
    """The working directory at construction, to go back to after FMU calls."""

    def __init__(self):
        self.folder = _cwd()

    def restore(self, what: str) -> str | None:
        """Go back to the kept folder if `what` (e.g. "component 'c': fmi2Instantiate") moved the process
        elsewhere; returns the folder it had moved to (None when nothing changed)."""
        if self.folder is None:
            return None
        now = _cwd()
        if now == self.folder:
            return None
        now = now or "a folder that was then removed"
        try:
            os.chdir(self.folder)
        except OSError as error:
            warnings.warn(WorkingDirectoryWarning(f"{what} changed the working directory to {now}, and it could "
                                                  f"not be put back to {self.folder}: {error.strerror}"), stacklevel=2)
            return now
        if what not in _WARNED:
            _WARNED.add(what)
            warnings.warn(WorkingDirectoryWarning(f"{what} changed the working directory to {now}; put back to "
                                                  f"{self.folder}"), stacklevel=2)
        return now
