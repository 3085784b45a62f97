"""Record variables into a float64 numpy structured array with a `time` column (FMPy's result format)."""
from __future__ import annotations

from array import array

import numpy as np

from cosim.master.coupling import Coupling
from cosim.master.observers.base import StepObserver


class Recorder(StepObserver):
    """Columns `component.variable` as given to the Coupling; rows appended by `sample(t)` (as an observer: after
    every `every`-th macro step), each labelled with the time its values hold. Values come from the coupling's published values, fetched at most once per step, and
    are kept in a flat array of doubles (8 bytes a value, no per-row objects)."""

    def __init__(self, coupling: Coupling, columns: list[str], every: int = 1):
        self.columns, self.every = list(columns), every
        self._coupling = coupling
        self._slots = coupling.record_slots
        self._data = array("d")
        self._blocks: list[np.ndarray] = []  # rows recorded before _data's, in order (the compiled loop's)

    def sample(self, t: float) -> None:
        values_of = self._coupling.outputs_of
        row = [values_of(i)[slot] if i is not None else slot.get()[0] for i, slot in self._slots]
        data = self._data  # appended only once the row is complete: a failed read leaves no half row
        data.append(t)
        data.extend(row)

    def observe(self, steps_done: int, t: float) -> None:
        self.sample(t)

    def extend_rows(self, rows: np.ndarray) -> None:
        """Append complete rows (time, then the columns) recorded elsewhere (the compiled loop); the array is kept,
        not copied, and must not be changed afterwards."""
        if len(self._data):
            self._blocks.append(np.frombuffer(self._data, dtype=np.float64).reshape(-1, 1 + len(self.columns)).copy())
            self._data = array("d")
        if len(rows):
            self._blocks.append(np.asarray(rows, dtype=np.float64))

    def result(self) -> np.ndarray:
        """The rows recorded so far as a structured array (float64 fields: time, then the columns)."""
        dtype = np.dtype([("time", np.float64)] + [(name, np.float64) for name in self.columns])
        complete = len(self._data) // len(dtype.names) * len(dtype.names)
        tail = np.frombuffer(self._data, dtype=np.float64, count=complete) if complete else np.empty(0)
        table = np.concatenate([b.reshape(-1) for b in self._blocks] + [tail]) if self._blocks else tail.copy()
        return table.view(dtype).reshape(-1)
