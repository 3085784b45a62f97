"""phd-cosim: co-simulation of the PHD impedance controller FMU with a 1-DOF arm plant FMU.

The public API of the master: describe a System, run it with simulate(system, SimulationConfig(...)), get a
numpy structured array with a `time` column. The names are imported on first use, so `python -m cosim.cli`
installs its signal handlers before numpy and fmpy load."""
from __future__ import annotations

import importlib

_EXPORTS = {"PartialResultError": "execution", "SimulationConfig": "execution", "simulate": "execution",
            "ConfigurationError": "slave", "SimulationError": "slave",
            "Component": "system", "Connection": "system", "System": "system"}

__version__ = "0.1.0"
__all__ = ["Component", "ConfigurationError", "Connection", "PartialResultError", "SimulationConfig",
           "SimulationError", "System", "simulate"]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
