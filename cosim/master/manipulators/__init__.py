"""Manipulators change inputs over time (reference trajectories, disturbances) before each macro step."""
from cosim.master.manipulators.input_signals import InputSignals

__all__ = ["InputSignals"]
