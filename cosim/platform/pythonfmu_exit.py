"""Defuse pythonfmu 0.7.0's double release at process exit.

Every pythonfmu binary keeps its interpreter guard in a namespace-scope `std::shared_ptr<PyState>`. At exit the
C++ static destructor destroys that shared_ptr (dropping the last reference, freeing the control block), and then
the library's ELF destructor `onLibraryUnload` calls `finalizePythonInterpreter()`, which resets the destroyed
shared_ptr again: a reference count in freed memory is decremented, glibc later aborts in some other free
("corrupted double-linked list", SIGABRT after a successful run).

This happens only to a binary still loaded at exit: fmpy unloads an FMU's library when its instance is freed,
and dlclose runs the ELF destructor before the static one (harmless), but a pythonfmu binary often stays loaded
(seen: the first one a process loads stays mapped after its instances are freed; it exports STB_GNU_UNIQUE C++
symbols, which make glibc keep it; pooled instances, cosim.platform.instance_pool, keep theirs loaded too), so its
destructors wait for exit(), which runs the static destructors first.

The binary exports `finalizePythonInterpreter()` (extern "C"). Calling it once ourselves from an exit function
(after the runs have freed their instances, before the C++ static destructors) empties the shared_ptr while it
is alive; the static destructor and the ELF destructor then find a null pointer and touch no memory. With a
Python host the PyState never initialized or finalizes the interpreter (it found it running), so the call only
joins the PyState's finished worker thread. An instance still alive at exit keeps its own reference, so its
PyState simply outlives the call (never destroyed, as before).
"""
from __future__ import annotations

import atexit
import ctypes
import os

_PATHS: list[str] = []  # every pythonfmu binary this process loaded, in load order


def release_at_exit(library: ctypes.CDLL) -> None:
    """At interpreter exit, call finalizePythonInterpreter() of `library` if it is still loaded then."""
    if not _PATHS:
        atexit.register(release_all)
    if library._name not in _PATHS:
        _PATHS.append(library._name)


def release_all() -> None:
    """Empty the PyState shared_ptr of every registered binary that is still loaded (safe to call again).

    A binary fmpy unloaded is not looked up by its old handle (dangling after dlclose): RTLD_NOLOAD finds it by
    its path only if it is still mapped."""
    while _PATHS:
        path = _PATHS.pop()
        try:
            library = ctypes.CDLL(path, mode=os.RTLD_NOLOAD)
            finalize = library.finalizePythonInterpreter
        except (OSError, AttributeError):  # unloaded already (destructors ran safely), or not this pythonfmu
            continue
        finalize.argtypes, finalize.restype = [], None
        finalize()
