"""SSP 1.0 adapters around the in-memory System: `write_ssp` and `read_ssp` (with the FMUs inside the archive).

What SSP cannot express (signals, the variables to record) goes to a signals file beside the archive
(cosim.formats.signals_file).

The names are imported on first use: a run that only catches SspError (cosim.formats.ssp.values) loads no reader,
writer or XML library."""
from __future__ import annotations

import importlib

_EXPORTS = {"SspError": "values", "read_ssp": "reader", "write_ssp": "writer"}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
