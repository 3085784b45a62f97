"""Record Real variables into a float64 numpy structured array with a `time` column (FMPy's result format)."""
from __future__ import annotations

import numpy as np

from ..coupling import Coupling


class Recorder:
    """Columns `component.variable` as given to the Coupling; rows appended by `sample(t)`, each labelled with the
    time its values hold. Values come from the coupling's published values, fetched at most once per step."""

    def __init__(self, coupling: Coupling, columns: list[str], capacity: int):
        self.columns = list(columns)
        self._coupling = coupling
        self._slots = coupling.record_slots
        self._table = np.empty((capacity, 1 + len(self.columns)))
        self._rows = 0

    def sample(self, t: float) -> None:
        values_of = self._coupling.outputs_of
        row = self._table[self._rows]
        row[0] = t
        row[1:] = [values_of(i)[slot] if i is not None else slot.get()[0] for i, slot in self._slots]
        self._rows += 1

    def result(self) -> np.ndarray:
        """The rows recorded so far as a structured array (float64 fields: time, then the columns)."""
        dtype = np.dtype([("time", np.float64)] + [(name, np.float64) for name in self.columns])
        table = np.ascontiguousarray(self._table[: self._rows])
        return table.view(dtype).reshape(-1)
