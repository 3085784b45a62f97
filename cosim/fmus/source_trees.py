"""Where the sources of the project's FMUs are: the `fmu_src` and `plants` packages (installed beside `cosim`), and
the master's signal functions that SignalSource.fmu bundles."""
from __future__ import annotations

from pathlib import Path

import fmu_src
import plants

from cosim.master import signals

FMU_SRC = Path(fmu_src.__file__).resolve().parent
PLANTS = Path(plants.__file__).resolve().parent
BUILDERS = Path(__file__).resolve().parent  # this package: how the FMUs are built is part of what they are
SIGNALS_MODULE = Path(signals.__file__).resolve()
