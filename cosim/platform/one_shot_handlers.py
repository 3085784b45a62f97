"""SIGINT/SIGTERM handlers that fire once at the C level (SA_RESETHAND), so a second signal stops the process even
while one C call holds the GIL (a pythonfmu FMU's `sum(range(10**13))`), when no Python thread can run.

Python's signal.signal installs its C handler without SA_RESETHAND; `make_one_shot(signum)` reads that handler back
with sigaction and writes it again with SA_RESETHAND: the first signal then both trips Python's flag (and the
wake-up pipe) and gives the signal its default action back. The hard-stop watcher (cosim.platform.interrupts)
calls `make_one_shot` again as soon as it reads the first signal, so with a free GIL the second signal is Python's
again. Linux with glibc on x86_64 or aarch64 only (the struct layout below); elsewhere every function does nothing.
"""
from __future__ import annotations

import ctypes
import platform
import sys

SA_RESETHAND = 0x80000000


class _Sigaction(ctypes.Structure):
    """glibc's struct sigaction on 64-bit Linux: handler, sigset_t (1024 bits), int flags (+ padding), restorer."""
    _fields_ = [("handler", ctypes.c_void_p), ("mask", ctypes.c_ubyte * 128), ("flags", ctypes.c_int),
                ("restorer", ctypes.c_void_p)]


def _libc():
    if not sys.platform.startswith("linux") or platform.machine() not in ("x86_64", "aarch64") \
            or platform.libc_ver()[0] != "glibc":
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.sigaction.argtypes = [ctypes.c_int, ctypes.POINTER(_Sigaction), ctypes.POINTER(_Sigaction)]
        return libc
    except (OSError, AttributeError):
        return None


_LIBC = _libc()
SUPPORTED = _LIBC is not None


def _current(signum: int) -> _Sigaction | None:
    old = _Sigaction()
    if _LIBC.sigaction(signum, None, ctypes.byref(old)) != 0:
        return None
    return old


def make_one_shot(signum: int) -> bool:
    """Add SA_RESETHAND to the handler installed for `signum` (any thread; ~1 us). A default or ignored disposition
    is left alone. Returns whether the handler is now one-shot."""
    if _LIBC is None:
        return False
    action = _current(signum)
    if action is None or action.handler in (None, 1):  # SIG_DFL (NULL) or SIG_IGN (1): nothing to reset
        return False
    action.flags = ctypes.c_int(action.flags | SA_RESETHAND).value  # as the C int (bit 31 set: negative)
    return _LIBC.sigaction(signum, ctypes.byref(action), None) == 0


def install_again(signum: int, action: _Sigaction) -> None:
    """Write `action` (a value `snapshot` returned) back for `signum`, from any thread."""
    if _LIBC is not None and action is not None:
        _LIBC.sigaction(signum, ctypes.byref(action), None)


def snapshot(signum: int) -> _Sigaction | None:
    """The sigaction installed for `signum` now (None where unsupported)."""
    return None if _LIBC is None else _current(signum)


def is_one_shot(signum: int) -> bool:
    action = None if _LIBC is None else _current(signum)
    return bool(action is not None and action.flags & SA_RESETHAND)


__all__ = ["SA_RESETHAND", "SUPPORTED", "install_again", "is_one_shot", "make_one_shot", "snapshot"]
