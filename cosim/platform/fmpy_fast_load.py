"""fmpy's FMU2Slave, with its function table looked up once per process instead of once per instance.

fmpy's `_loadFunctions` derives every fmi2 function's ctypes argtypes and restype from the Python wrappers'
signatures with `inspect`, for every instance: about 2 ms, which is most of what instantiating a C FMU costs (a
design map instantiates hundreds). The derivation depends only on the class, so it is made once with fmpy's own
code and replayed on each new library; the functions, their argument types and fmpy's wrappers are the same."""
from __future__ import annotations

from fmpy.fmi2 import FMU2Slave

_TABLES: dict[type, list[tuple]] = {}  # class -> [(name, argnames, argtypes, restype)] as fmpy derived them


class FMU2SlaveFastLoad(FMU2Slave):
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
