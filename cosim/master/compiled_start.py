"""A prepared run's start in compiled code: set-up, start values, signals at the start time, initialization and the
first row, in one call of cosim.master.compiled_kernel.start_run instead of about 30 Python-level FMI calls (README,
"Sweeps and design maps": where a serial run's time goes).

It makes the calls of the Python path (cosim.master.prepared_run._run) in the same order, on the same values, so
the run's rows are the same bit for bit (tests/master/test_compiled_starts_equal_python_starts.py). It is taken
only where nothing of the Python path is skipped: every component an FMI 2.0 co-simulation adapter that offers
NativeStartCalls (this project's native twins: no host check is due after their calls), the compiled loop chosen,
an algorithm that leaves initialization in dependency order (Gauss-Seidel, jacobi-exchange-before-step) with no
loop to solve there, signals on Real inputs only, start values that are numbers. A run whose start values cannot
go this way (a String, an integer beyond int32) starts through Python; a start whose call fails leaves the
instances in doubt, and the caller runs it again on fresh instances through Python, which says what failed."""
from __future__ import annotations

import numpy as np

from cosim.master.algorithms.base import Algorithm
from cosim.master.initialization import is_loop
from cosim.master.signals import value_before

INT32 = (-2 ** 31, 2 ** 31 - 1)
KINDS = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2}  # compiled_kernel.REAL, INTEGER, BOOLEAN


class CompiledStart:
    """The start of runs of one prepared shape (its Coupling, InputSignals and CompiledLoop)."""

    def __init__(self, coupling, inputs, compiled, calls):
        self.coupling, self.inputs, self.compiled = coupling, inputs, compiled
        self.calls = np.array([list(c) for c in calls], dtype=np.int64)
        self.init_order = np.array(coupling.init_order, dtype=np.int64)
        self.width = 1 + len(compiled.arrays.rec_comp)
        self._layouts: dict = {}  # the start values' names (per component, in order) -> _layout

    @classmethod
    def for_shape(cls, coupling, algorithm, inputs, compiled) -> "CompiledStart | None":
        """A CompiledStart where every condition of the module docstring holds, else None."""
        if compiled is None or type(algorithm).initialize is not Algorithm.initialize:
            return None
        if inputs.drives_discrete or any(is_loop(coupling, group) for group in coupling.init_groups):
            return None
        calls = [slave.native_start_calls() for slave in coupling.slaves]
        if any(c is None for c in calls) or any(int(abi) != 2 for abi in compiled.arrays.abi):
            return None
        return cls(coupling, inputs, compiled, calls)

    def _layout(self, names: tuple):
        """For start values of these names (per component, in order): (kinds, value references, first entry and
        count per component) as the kernel takes them, or None where one of them cannot go this way."""
        kinds, vrs = [], []
        for slave, known in zip(self.coupling.slaves, names):
            for name in known:
                try:
                    v = slave.variable(name)
                except Exception:  # noqa: BLE001 - the Python path raises it, at the point it does
                    return None
                if v.type not in KINDS:
                    return None
                kinds.append(KINDS[v.type])
                vrs.append(v.valueReference)
        lengths = [len(known) for known in names]
        starts_at = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
        return (kinds, starts_at, np.array(lengths, dtype=np.int64), np.array(kinds, dtype=np.int64),
                np.array(vrs, dtype=np.uint32))

    def _tape(self, starts: list[dict]):
        """The start values as the kernel's arrays, in the given order; None where one cannot go this way."""
        names = tuple(tuple(values) for values in starts)
        layout = self._layouts.get(names, False)
        if layout is False:
            layout = self._layouts[names] = self._layout(names)
        if layout is None:
            return None
        kinds, starts_at, lengths, kind_array, vrs = layout
        values = [value for component in starts for value in component.values()]
        try:
            reals = [float(v) if k == 0 else 0.0 for k, v in zip(kinds, values)]
            ints = [0 if k == 0 else int(v) if k == 1 else (1 if bool(v) else 0) for k, v in zip(kinds, values)]
        except (TypeError, ValueError, OverflowError):
            return None  # the Python path says what is wrong with it
        if ints and not (INT32[0] <= min(ints) and max(ints) <= INT32[1]):
            return None
        return (starts_at, lengths, kind_array, vrs, np.array(reals, dtype=np.float64),
                np.array(ints, dtype=np.int32))

    def run(self, starts: list[dict], t0: float):
        """Start a run at t0 [s] with `starts` (per component {variable: value}): the first row (an array of one
        row: time, then the recorded columns), None when these start values must go through Python (nothing was
        called), or False when a call failed (the instances are in doubt)."""
        tape = self._tape(starts)
        if tape is None:
            return None
        functions = self.compiled.sig_functions
        sig0 = np.array([[value_before(f, t0) for f in functions]], dtype=np.float64) if functions else np.zeros((1, 1))
        row = np.empty((1, self.width))
        if not _start_run()(self.compiled.arrays, float(t0), self.calls, *tape, self.init_order, sig0, row):
            return False
        for slave in self.coupling.slaves:
            slave.initialized = True  # (their times: CompiledLoop.store_state, from the kernel's slave_time)
        return row


_START_RUN = []


def _start_run():
    """cosim.master.compiled_kernel.start_run (imported on first use: it loads numba)."""
    if not _START_RUN:
        from cosim.master.compiled_kernel import start_run

        _START_RUN.append(start_run)
    return _START_RUN[0]


__all__ = ["CompiledStart"]
