"""SSP 1.0 adapters around the in-memory System: `write_ssp` and `read_ssp` (with the FMUs inside the archive).

What SSP cannot express (signals, the variables to record) goes to a signals file beside the archive
(cosim.formats.signals_file).

The names are imported on first use: a run that only catches SspError (cosim.formats.ssp.values) loads no reader,
writer or XML library."""
from __future__ import annotations

from cosim.platform.lazy_exports import lazy_exports

_EXPORTS = {"SspError": "values", "read_ssp": "reader", "write_ssp": "writer"}
__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
