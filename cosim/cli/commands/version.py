"""`phd-cosim --version`: the package version and the standards it reads and writes."""
from __future__ import annotations

from cosim.platform.version import package_version

FMI_VERSIONS = ("FMI 2.0 co-simulation and model exchange, FMI 3.0 co-simulation with Event Mode, periodic and "
                "triggered input clocks, output clocks and early return, FMI 3.0 model exchange")  # FMUs it runs
SSP_VERSIONS = "SSP 1.0"                 # what `ssp`/`export-ssp` write and `simulate` reads


def version_text() -> str:
    return f"phd-cosim {package_version()} ({FMI_VERSIONS}; {SSP_VERSIONS})"
