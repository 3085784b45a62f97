"""phd-cosim: co-simulation of the PHD impedance controller FMU with a 1-DOF arm plant FMU.

The public API of the master: describe a System, run it with simulate(system, SimulationConfig(...)), get a
numpy structured array with a `time` column."""
from .execution import PartialResultError, SimulationConfig, simulate
from .slave import ConfigurationError, SimulationError
from .system import Component, Connection, System

__version__ = "0.1.0"
__all__ = ["Component", "ConfigurationError", "Connection", "PartialResultError", "SimulationConfig",
           "SimulationError", "System", "simulate"]
