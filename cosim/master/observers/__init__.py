"""Observers see a run after its macro steps: the recorder of results, and functions called every n steps."""
from cosim.master.observers.periodic import Observer
from cosim.master.observers.recorder import Recorder

__all__ = ["Observer", "Recorder"]
