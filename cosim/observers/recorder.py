"""Record Real variables into a float64 numpy structured array with a `time` column (FMPy's result format)."""
from __future__ import annotations

import numpy as np

from ..slave import FmuSlave


class Recorder:
    """Columns `component.variable`; rows appended by `sample(t)`, each labelled with the time its values hold."""

    def __init__(self, slaves: list[FmuSlave], names: list[str], capacity: int):
        by_name = {s.name: s for s in slaves}
        groups: dict[str, list[str]] = {}
        for qualified in names:
            component, variable = qualified.split(".", 1)
            groups.setdefault(component, []).append(variable)
        self.columns = [f"{c}.{v}" for c, vs in groups.items() for v in vs]
        self._access = [by_name[c].reals_out(vs) for c, vs in groups.items()]
        self._table = np.empty((capacity, 1 + len(self.columns)))
        self._rows = 0

    def sample(self, t: float) -> None:
        row = self._table[self._rows]
        row[0] = t
        k = 1
        for access in self._access:
            row[k:k + access.n] = access.get()
            k += access.n
        self._rows += 1

    def result(self) -> np.ndarray:
        """The rows recorded so far as a structured array (float64 fields: time, then the columns)."""
        dtype = np.dtype([("time", np.float64)] + [(name, np.float64) for name in self.columns])
        table = np.ascontiguousarray(self._table[: self._rows])
        return table.view(dtype).reshape(-1)
