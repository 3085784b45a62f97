"""fmpy's FMU2Slave, with its function table looked up once per process instead of once per instance, and (share=True)
its binary loaded once per process for all its instances.

fmpy's `_loadFunctions` derives every fmi2 function's ctypes argtypes and restype from the Python wrappers'
signatures with `inspect`, for every instance: about 2 ms, which is most of what instantiating a C FMU costs (a
design map instantiates hundreds). The derivation depends only on the class, so it is made once with fmpy's own
code and replayed on each new library; the functions, their argument types and fmpy's wrappers are the same.

fmpy's FMU2Slave also dlopens the binary per instance and dlcloses it in freeInstance: a sweep whose runs free
their instances unloaded and loaded (relocated, constructors run) each binary once per run. With share=True the
first instance of a binary file loads it (through fmpy), later ones take that loaded library and its function
table, and freeInstance only counts it down; the library stays loaded while the process runs and is unloaded at
interpreter exit once no instance uses it (FMI 2.0 allows many instances of one loaded library; the caller passes
share=False for an FMU whose canBeInstantiatedOnlyOncePerProcess is true, or whose binary must not be unloaded).
"""
from __future__ import annotations

import atexit
import os
import threading

import fmpy
from fmpy.fmi2 import FMU2Slave

_TABLES: dict[type, list[tuple]] = {}  # class -> [(name, argnames, argtypes, restype)] as fmpy derived them


class SharedLibrary:
    """One loaded binary: fmpy's attributes of the instance that loaded it (`template`), its function table and how
    many instances use it (`users`); unload_at_exit: dlclose it at interpreter exit when no instance uses it."""

    def __init__(self, path: str, first: "FMU2SlaveFastLoad", unload_at_exit: bool):
        self.path, self.dll, self.unload_at_exit, self.users = path, first.dll, unload_at_exit, 0
        self.template = dict(first.__dict__)
        self.functions = dict(first._functions)


_LIBRARIES: dict[str, SharedLibrary] = {}  # real path of a binary -> its loaded library (share=True)
_LOCK = threading.Lock()
_EXITING = [False]


def library_path(unzip_directory: str, model_identifier: str) -> str:
    """The binary fmpy loads for this platform, as a real path (the key of the loaded libraries)."""
    return os.path.realpath(os.path.join(unzip_directory, "binaries", fmpy.platform,
                                         model_identifier + fmpy.sharedLibraryExtension))


def loaded_libraries() -> dict[str, int]:
    """{binary path: instances using it} of the libraries loaded once for all their instances."""
    with _LOCK:
        return {path: library.users for path, library in _LIBRARIES.items()}


class FMU2SlaveFastLoad(FMU2Slave):
    def __init__(self, share: bool = False, unload_at_exit: bool = True, **kwargs):
        self._shared, self._library = share, None
        if not share:
            super().__init__(**kwargs)
            return
        path = library_path(kwargs["unzipDirectory"], kwargs["modelIdentifier"])
        with _LOCK:
            library = _LIBRARIES.get(path)
        if library is None:
            super().__init__(**kwargs)  # fmpy's dlopen (and the working-directory dance around it), once
            with _LOCK:
                library = _LIBRARIES.setdefault(path, SharedLibrary(path, self, unload_at_exit))
        else:
            self.__dict__.update(library.template)  # fmpy's attributes as its __init__ left them
            self.guid, self.modelIdentifier = kwargs["guid"], kwargs["modelIdentifier"]
            self.unzipDirectory = kwargs["unzipDirectory"]
            self.instanceName = kwargs.get("instanceName") or self.modelIdentifier
            self.dll, self._functions, self.component, self.callbacks = library.dll, dict(library.functions), None, None
        with _LOCK:
            library.users += 1
        self._library = library

    def _loadFunctions(self) -> None:
        table = _TABLES.get(type(self))
        if table is None:
            super()._loadFunctions()  # fmpy's derivation, once; then read back what it set
            _TABLES[type(self)] = [(name, f.argnames, list(f.argtypes), f.restype)
                                   for name, f in self._functions.items()]
            return
        for name, argnames, argtypes, restype in table:
            function = getattr(self.dll, name)
            function.argnames, function.argtypes, function.restype = argnames, argtypes, restype
            self._functions[name] = function

    def freeLibrary(self) -> None:
        """Unload the binary (share=False, as fmpy does), or count this instance off its shared library."""
        if not self._shared:
            super().freeLibrary()
            return
        library, self._library = self._library, None
        if library is None:  # counted off already
            return
        with _LOCK:
            library.users -= 1
            unload = _EXITING[0] and library.users == 0 and library.unload_at_exit
            if unload:
                _LIBRARIES.pop(library.path, None)
        if unload:
            fmpy.freeLibrary(library.dll._handle)


@atexit.register
def _unload_unused() -> None:
    """At interpreter exit: unload the shared libraries no instance uses; the others are unloaded when their last
    instance is freed (the instance pool frees its instances at exit after this runs)."""
    _EXITING[0] = True
    with _LOCK:
        unused = [lib for lib in _LIBRARIES.values() if lib.users == 0 and lib.unload_at_exit]
        for library in unused:
            del _LIBRARIES[library.path]
    for library in unused:
        fmpy.freeLibrary(library.dll._handle)
