"""The master's macro-step loop compiled with numba: the same FMI calls as the Python loop, in the same order, with
the same lazy reads of published outputs, made straight through the FMUs' fmi2GetReal / fmi2SetReal / fmi2DoStep
function pointers, for native and pythonfmu FMUs alike. Results equal the Python loop's bit for bit.

Why numba and not a C loop compiled at run time: numba comes from the package registry as a wheel (no compiler
needed on the user's machine), calls a function pointer in ~10 ns, and caches the compiled loop on disk; a C loop
would need gcc on every machine that runs a simulation.

The run is cut into chunks (from 1024 steps, growing while a chunk takes under CHUNK_SECONDS / 2, ending where an
observer is due): signals are evaluated for a chunk's grid points before it (cosim.master.signal_arrays: the floats the
Python loop's scalar calls give), the progress bar and observers get control between chunks, and a signal or the
timeout stops the run before the next step (the kernel reads StopFlag.mirror). What the compiled loop does not do
(Integer/Boolean connections or recorded variables, discard retries, other algorithms) is left to the Python
loop: `unsupported()` says why.
"""
from __future__ import annotations

import ctypes
import time
from typing import Callable, Sequence

import numpy as np

from cosim.errors import SimulationError
from cosim.master.signal_arrays import signal_on_grid

OK_CODE, GET_FAILED, SET_FAILED, STEP_FAILED, NAN_OUTPUT, SIGNAL_SET_FAILED, STOPPED = range(7)


def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


_KERNEL = None


def _kernel():
    """The compiled chunk runner (built on first use, cached on disk by numba)."""
    global _KERNEL
    if _KERNEL is None:
        from cosim.master import compiled_kernel as _compiled_kernel

        _KERNEL = _compiled_kernel.run_chunk
    return _KERNEL


def unsupported(coupling, algorithm, retry) -> str:
    """'' when the compiled loop can run this system, else why not (one sentence)."""
    from cosim.master.algorithms import GaussSeidel, Jacobi

    if retry is not None:
        return "discard retries need the Python loop"
    if type(algorithm) not in (GaussSeidel, Jacobi) or getattr(algorithm, "order", None) is not None:
        return f"algorithm {type(algorithm).__name__} has no compiled form"
    if any(coupling.discrete):
        return "Integer/Boolean connections need the Python loop"
    if any(i is None for i, _ in coupling.record_slots):
        return "recorded Integer/Boolean variables need the Python loop"
    if not numba_available():
        return "numba is not installed"
    return ""


LOOPS = ("auto", "python", "compiled")
CHUNK_SECONDS = 0.05  # aim: the bar, interrupts and the timeout get control about this often [s]
MAX_CHUNK = 2 ** 20   # steps per chunk at most (the chunk's signal values and rows are held in memory)


def choose(mode: str, coupling, algorithm, signals, recorder, every: int, retry) -> "CompiledLoop | None":
    """The compiled loop for this run, or None for the Python loop: mode 'python' always, 'auto' and 'compiled'
    when `unsupported` finds nothing ('compiled' without numba is refused: it was asked for explicitly)."""
    if mode == "python":
        return None
    reason = unsupported(coupling, algorithm, retry)
    if reason == "numba is not installed" and mode == "compiled":
        raise ValueError("loop = 'compiled' needs numba: pip install numba (or use loop = 'auto' or 'python')")
    return None if reason else CompiledLoop(coupling, algorithm, signals, recorder, every)


def _address(function) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value


class CompiledLoop:
    """The arrays one run's compiled loop works on, built once from the Coupling, the signals and the recorder."""

    def __init__(self, coupling, algorithm, signals, recorder, every: int):
        from cosim.master.algorithms import Jacobi

        self.coupling, self.signals, self.recorder, self.every = coupling, signals, recorder, every
        slaves = coupling.slaves
        n = len(slaves)
        self.jacobi = isinstance(algorithm, Jacobi)
        self.comps = np.array([getattr(s.component, "value", s.component) or 0 for s in slaves], dtype=np.int64)
        self.get_fn = np.array([_address(s.raw_get_real) for s in slaves], dtype=np.int64)
        self.set_fn = np.array([_address(s.raw_set_real) for s in slaves], dtype=np.int64)
        self.step_fn = np.array([_address(s._raw_do_step) for s in slaves], dtype=np.int64)
        self.out_vr, self.out_start, self.out_len = _flatten([list(a.vrs) for a in coupling.outputs], np.uint32)
        self.out_vals = np.zeros(max(1, len(self.out_vr)))
        self.in_vr, self.in_start, self.in_len = _flatten([list(a.vrs) for a in coupling.inputs], np.uint32)
        self.in_vals = np.zeros(max(1, len(self.in_vr)))
        wires = coupling.wiring
        self.w_start, self.w_len = _offsets([len(w) for w in wires])
        flat = [wire for w in wires for wire in w]
        self.w_j = np.array([w[0] for w in flat], dtype=np.int64)
        self.w_src = np.array([w[1] for w in flat], dtype=np.int64)
        self.w_slot = np.array([w[2] for w in flat], dtype=np.int64)
        self.w_gain = np.array([float(w[3]) for w in flat], dtype=np.float64)
        self.w_off = np.array([float(w[4]) for w in flat], dtype=np.float64)
        self.order = np.array(coupling.step_order, dtype=np.int64)
        self.settle = np.array(coupling.settle, dtype=np.int64)
        self.multiples = np.array(coupling.multiples, dtype=np.int64)
        self.single_rate = bool(np.all(self.multiples == 1))
        groups = signals._groups if signals else []
        self.sig_slave = np.array([i for i, _, _ in groups], dtype=np.int64)
        self.sig_vr, self.sig_start, self.sig_len = _flatten([list(a.vrs) for _, a, _ in groups], np.uint32)
        self.sig_functions = [f for _, _, functions in groups for f in functions]
        self.sig_buffer = np.zeros(max(1, len(self.sig_vr)))
        self.rec_comp = np.array([i for i, _ in coupling.record_slots], dtype=np.int64)
        self.rec_slot = np.array([slot for _, slot in coupling.record_slots], dtype=np.int64)
        self.fresh = np.zeros(n, dtype=np.int8)
        self.slave_time = np.zeros(n)
        self.due = np.ones(n, dtype=np.int64)  # which components step at the current macro step (all: single rate)
        self.err = np.array([OK_CODE, 0, 0, 0, 0, -1], dtype=np.int64)  # code, step, component, status, index;
        # [5]: the component in (or last in) fmi2DoStep
        self.stop_now = np.zeros(1, dtype=np.int8)  # StopFlag.mirror: 1 stops before the next step

    def _load_state(self) -> None:
        """Copy the Python loop's view (fresh published values, slave times) into the arrays."""
        c = self.coupling
        for i, slave in enumerate(c.slaves):
            self.fresh[i] = bool(c._fresh[i])
            if c._fresh[i]:
                s = self.out_start[i]
                self.out_vals[s:s + self.out_len[i]] = c._values[i]
            self.slave_time[i] = slave.time

    def _store_state(self) -> None:
        c = self.coupling
        for i, slave in enumerate(c.slaves):
            c._fresh[i] = bool(self.fresh[i])
            if self.fresh[i]:
                s = self.out_start[i]
                c._values[i] = self.out_vals[s:s + self.out_len[i]].tolist()
            slave.time = float(self.slave_time[i])

    def run(self, grid, n_steps: int, h: float, bar, observers: Sequence, progress_chunk: int, stop=None,
            stopped: Callable[[float], None] = lambda t: None) -> None:
        """Take the macro steps 0 .. n_steps-1; rows go to the recorder, the bar and observers run between
        chunks. Failures raise the SimulationError the Python loop would raise, after the rows so far are kept.
        `stop` (a cosim.platform.interrupts.StopFlag) is seen before every step, as in the Python loop: the run then ends
        with stopped(t) at that step boundary t [s], which raises.

        A chunk starts at progress_chunk + 1 steps and doubles while one takes less than CHUNK_SECONDS / 2 (the
        bar and observers get control about every CHUNK_SECONDS), up to MAX_CHUNK steps; it ends early at the
        first step an observer is due at. Where chunks end does not change any value."""
        from cosim.master.fmi import fmi2_cs as slave_module

        if stop is not None:
            stop.mirror, self.stop_now[0] = self.stop_now, int(stop.stop)
        slave_module.STEPPING[0] = _Stepping(self)
        kernel = _kernel()
        self._load_state()
        ticks = (grid.start_ticks, grid.step_ticks, grid.denominator) if exact_grid(grid, n_steps) else (0, 0, 0)
        no_times = np.zeros(1)
        chunk = progress_chunk + 1
        n0 = 0
        while n0 < n_steps:
            started = time.perf_counter()
            n1 = min(n_steps, n0 + chunk)
            for observer in observers:  # end the chunk after the first step an observer is due at
                n1 = min(n1, (n0 // observer.every + 1) * observer.every)
            times = grid_times(grid, n0, n1) if self.sig_functions or not ticks[2] else no_times
            sig_vals = self._signal_values(times[:-1])
            rows = np.empty(((n1 - n0) // self.every + 1, 1 + len(self.rec_comp)))
            done = kernel(n0, n1, times, *ticks, h, self.jacobi, self.order, self.settle, self.multiples, self.single_rate,
                          self.comps, self.get_fn, self.set_fn, self.step_fn, self.out_vr, self.out_start,
                          self.out_len, self.out_vals, self.fresh, self.in_vr, self.in_start, self.in_len,
                          self.in_vals, self.w_start, self.w_len, self.w_j, self.w_src, self.w_slot, self.w_gain,
                          self.w_off, self.sig_slave, self.sig_start, self.sig_len, self.sig_vr, sig_vals,
                          self.rec_comp, self.rec_slot, self.every, rows, self.slave_time, self.due,
                          self.stop_now, self.err)
            self.recorder.extend_rows(rows[:done])
            self._store_state()
            if self.err[0] == STOPPED:
                stopped(grid(int(self.err[1])))
                raise SimulationError(f"stopped at t = {grid(int(self.err[1]))!r} s")
            if self.err[0] != OK_CODE:
                self._raise()
            bar.update(n1 - n0)
            for observer in observers:
                if n1 % observer.every == 0:
                    observer.function(n1, grid(n1))
            if n1 - n0 == chunk and chunk < MAX_CHUNK and time.perf_counter() - started < CHUNK_SECONDS / 2:
                chunk *= 2
            n0 = n1

    def _signal_values(self, times: np.ndarray) -> np.ndarray:
        """Each signal at each grid point, the floats the Python loop's scalar calls give (cosim.master.signal_arrays)."""
        if not self.sig_functions:
            return np.zeros((len(times), 1))
        return np.column_stack([signal_on_grid(f, times) for f in self.sig_functions])

    def _raise(self) -> None:
        code, _n, i, status, index = (int(v) for v in self.err[:5])
        slave = self.coupling.slaves[i]
        if code == GET_FAILED:
            slave.fail("fmi2GetReal", status)
        if code in (SET_FAILED, SIGNAL_SET_FAILED):
            slave.fail("fmi2SetReal", status)
        if code == STEP_FAILED:
            slave.fail("fmi2DoStep", status)
        name = self.coupling.outputs[i].names[index]
        raise SimulationError(f"{slave.name}.{name} is NaN at t = {slave.time!r} s")


class _Stepping:
    """What cosim.master.fmi.fmi2_cs.STEPPING[0] holds during a compiled run: the component in (or last in) fmi2DoStep, read
    by a run's timeout from the kernel's arrays while the kernel runs."""

    def __init__(self, loop: CompiledLoop):
        self._loop = loop

    def __bool__(self) -> bool:
        return bool(self._loop.err[5] >= 0)

    @property
    def name(self) -> str:
        return self._loop.coupling.slaves[int(self._loop.err[5])].name

    @property
    def time(self) -> float:
        return float(self._loop.slave_time[int(self._loop.err[5])])


EXACT = 2 ** 53  # integers below this convert to float64 exactly


def exact_grid(grid, n_last: int) -> bool:
    """Whether every grid(n), 0 <= n <= n_last, is computed exactly in float64: TimeGrid computes
    (start_ticks + n*step_ticks) / denominator with Python's correctly rounded int / int; when the integers are
    below 2**53 they convert to float64 exactly and the correctly rounded float division gives the same floats."""
    last = abs(grid.start_ticks) + abs(n_last) * abs(grid.step_ticks)
    return last < EXACT and grid.denominator < EXACT


def grid_times(grid, n0: int, n1: int) -> np.ndarray:
    """grid(n) for n = n0 .. n1 as float64 (vectorized where exact_grid holds: 40x faster than grid(n))."""
    if not exact_grid(grid, max(abs(n0), abs(n1))):
        return np.array([grid(n) for n in range(n0, n1 + 1)], dtype=np.float64)
    ticks = grid.start_ticks + np.arange(n0, n1 + 1, dtype=np.int64) * grid.step_ticks
    return ticks.astype(np.float64) / float(grid.denominator)


def _offsets(lengths: list[int]) -> tuple[np.ndarray, np.ndarray]:
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]) if lengths else np.zeros(0)
    return starts.astype(np.int64), np.array(lengths, dtype=np.int64)


def _flatten(lists: list[list], dtype) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    starts, lengths = _offsets([len(x) for x in lists])
    flat = np.array([v for x in lists for v in x], dtype=dtype)
    return (flat if flat.size else np.zeros(1, dtype=dtype)), starts, lengths
