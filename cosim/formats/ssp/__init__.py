"""SSP 1.0 adapters around the in-memory System: `write_ssp` and `read_ssp` (with the FMUs inside the archive).

What SSP cannot express (signals, the variables to record) goes to a signals file beside the archive
(cosim.formats.signals_file)."""
from cosim.formats.ssp.reader import read_ssp
from cosim.formats.ssp.values import SspError
from cosim.formats.ssp.writer import write_ssp

__all__ = ["SspError", "read_ssp", "write_ssp"]
