"""Observers record values during a run."""
from .recorder import Recorder

__all__ = ["Recorder"]
