"""Standard output kept for results alone while FMU code runs (`simulate --out -`): an FMU's printf() or print()
must not end up inside the CSV a pipe reads.

Inside `ResultsOnStdout(True)` file descriptor 1 (and so sys.stdout, C's stdout and any child's) points to standard
error; `writing()` points sys.stdout at the original standard output while the results are written. On leaving,
the pooled instances are freed first (their fmi2FreeInstance would otherwise run at exit and could print after the
CSV; cosim.platform.instance_pool) and C's stdio buffers flushed (what an FMU printed without flushing goes to
standard error, not to standard output at exit), and the copy of the original standard output is closed.
File descriptor 1 is not put back: it points to standard error for the rest of the process, so what runs after the
command (a pythonfmu FMU's atexit hook, a C library's atexit/destructor printf, stdio flushed at exit, the
interpreter's own shutdown) cannot reach standard output after the CSV either.
"""
from __future__ import annotations

import ctypes
import io
import os
import sys
from contextlib import contextmanager

from cosim.platform import instance_pool


class ResultsOnStdout:
    def __init__(self, active: bool):
        self.active = active
        self.saved: int | None = None
        self.stream = None

    def __enter__(self) -> "ResultsOnStdout":
        if not self.active:
            return self
        sys.stdout.flush()
        self.saved = os.dup(1)
        os.dup2(2, 1)
        self.stream = io.TextIOWrapper(io.FileIO(self.saved, "w", closefd=False), encoding=sys.stdout.encoding,
                                       errors=sys.stdout.errors, newline=None, write_through=False)
        return self

    @contextmanager
    def writing(self):
        """sys.stdout is the original standard output inside (nothing changes when not active)."""
        if not self.active:
            yield
            return
        _flush_c_streams()
        previous, sys.stdout = sys.stdout, self.stream
        try:
            yield
        finally:
            try:
                self.stream.flush()
            finally:
                sys.stdout = previous

    def __exit__(self, *_exc) -> None:
        if not self.active:
            return
        try:
            instance_pool.free_pooled_instances()
            sys.stdout.flush()
            _flush_c_streams()
        finally:
            try:
                self.stream.flush()  # the CSV through the copy; nothing of it waits in a buffer
            except (OSError, ValueError):  # a reader that went away is the caller's (cosim.cli) business
                pass
            os.close(self.saved)  # fd 1 stays on standard error: the reader sees end of file now


def _flush_c_streams() -> None:
    """fflush(NULL): the C library's buffered output (an FMU's printf) written now, to where fd 1 points now."""
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to ask (Windows: each FMU has its own runtime)
        pass
