"""The adapters from FMI to the master's component interface (cosim.master.fmu_interface): FMU files opened and
checked once (files), FMI 2.0 co-simulation (fmi2_cs), and `instantiate`, which picks the adapter from the model
description. These are the only modules of the master that name an FMI function or import fmpy's fmi2 module."""
from __future__ import annotations

from pathlib import Path

from cosim.errors import ConfigurationError
# importing open_fmu registers the exit hooks (extracted files, pooled instances)
from cosim.master.fmi.files import SUPPORTED, open_fmu, unsupported_kind


def instantiate(name: str, fmu_path, reuse: bool = True):
    """An FmuInstance of the FMU file `fmu_path` named `name`, through the adapter for its FMI version and
    interface; ConfigurationError names the component when no adapter fits. reuse: see FmuSlave."""
    md, _ = open_fmu(name, fmu_path)  # checked and parsed once per file (the adapter opens it again for free)
    version = str(md.fmiVersion)
    if version == "2.0" and md.coSimulation is not None:
        from cosim.master.fmi.fmi2_cs import FmuSlave

        return FmuSlave(name, fmu_path, reuse)
    raise ConfigurationError(f"component {name!r}: {Path(fmu_path).name} is {unsupported_kind(md)}; {SUPPORTED}")


__all__ = ["instantiate"]
