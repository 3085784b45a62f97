"""Observers see a run after its macro steps (cosim.master.observers.base): the recorder of results, the progress
bar, and the user's functions called every n steps."""
from cosim.master.observers.base import StepObserver
from cosim.master.observers.periodic import Observer
from cosim.master.observers.progress import ProgressBar
from cosim.master.observers.recorder import Recorder

__all__ = ["Observer", "ProgressBar", "Recorder", "StepObserver"]
