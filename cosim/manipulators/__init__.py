"""Manipulators change inputs over time (reference trajectories, disturbances) before each macro step."""
from .input_signals import InputSignals

__all__ = ["InputSignals"]
