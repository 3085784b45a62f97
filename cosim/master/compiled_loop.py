"""The master's macro-step loop compiled with numba: the same calls into the components as the Python loop, in the
same order, with the same lazy reads of published outputs, made straight through the C functions each component
offers (FmuInstance.native_calls, cosim.master.fmu_interface: for FMI 2.0 its get-Real, set-Real and do-step
functions), for native and pythonfmu FMUs alike. Results equal the Python loop's bit for bit.

Why numba and not a C loop compiled at run time: numba comes from the package registry as a wheel (no compiler
needed on the user's machine), calls a function pointer in ~10 ns, and caches the compiled loop on disk; a C loop
would need gcc on every machine that runs a simulation.

The run is cut into chunks (from 1024 steps, growing while a chunk takes under CHUNK_SECONDS / 2, ending where an
observer is due): signals are evaluated for a chunk's grid points before it (cosim.master.signal_arrays: the floats the
Python loop's scalar calls give), the observers (the progress bar, the user's) get control between chunks, and a
signal or the timeout stops the run before the next step (the kernel reads StopFlag.mirror). Recorded Integers
and Booleans are read with the components' get_integer / get_boolean into float64 rows (exact) as the Recorder
does. What the compiled loop does not do (Integer/Boolean connections, signals on Integer/Boolean inputs,
discard retries, other algorithms, components without native calls) is left to the Python loop: `unsupported()`
says why. FMI 3.0 co-simulation components run here too, through FMI 3.0's signatures (NativeCalls.abi = 3: its
get-Float64, set-Float64 and get-Int32 with their count of values, its do-step with its flags, a set flag ending the
chunk as the Python loop ends the step); their recorded Booleans and integers other than Int32 need the Python
loop. Model-exchange components (the model-exchange adapter of
cosim.master.fmi: the master integrates their states with a Python solver driving CVODE or RK4) offer no native
calls, so a system with one runs the Python loop, with the same
result, whatever `loop` asks for ('compiled' included: as for any system this loop cannot run).
"""
from __future__ import annotations

import importlib.util
import sys
import time
from typing import Callable, Sequence

import numpy as np

from cosim.errors import SimulationError
from cosim.master.algorithms import GaussSeidel, Jacobi, JacobiExchangeAfterStep
from cosim.master.compiled_layout import (ERR_CODE, ERR_COMPONENT, ERR_INDEX, ERR_STATUS, ERR_STEP, ERR_STEPPING,
                                          GET_DISCRETE_FAILED, GET_FAILED, OK_CODE, SET_FAILED, SIGNAL_SET_FAILED,
                                          STEP_FAILED, STOPPED, KernelArrays, new_error_array)


def numba_available() -> bool:
    """Whether numba can be imported, found without importing it (importing it takes about 0.4 s)."""
    if "numba" in sys.modules:
        return True
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):
        return False


_KERNEL = None


def _kernel():
    """The compiled chunk runner (built on first use, cached on disk by numba)."""
    global _KERNEL
    if _KERNEL is None:
        from cosim.master import compiled_kernel as _compiled_kernel

        _KERNEL = _compiled_kernel.run_chunk
    return _KERNEL


def unsupported(coupling, algorithm, retry, signals=None) -> str:
    """'' when the compiled loop can run this system (with these InputSignals), else why not (one sentence)."""
    if retry is not None:
        return "discard retries need the Python loop"
    if signals and signals.drives_discrete:
        return "signals on Integer/Boolean inputs need the Python loop"
    compiled = (GaussSeidel, Jacobi, JacobiExchangeAfterStep)
    if type(algorithm) not in compiled or getattr(algorithm, "order", None) is not None:
        return f"algorithm {type(algorithm).__name__} has no compiled form"
    if any(coupling.discrete):
        return "Integer/Boolean connections need the Python loop"
    for slave in coupling.slaves:
        if slave.native_calls() is None:
            return f"component {slave.name!r} offers no native calls ({type(slave).__name__})"
    for i, reader in getattr(coupling, "record_groups", ()):
        if not _discrete_getter(coupling.slaves[i].native_calls(), reader):
            return f"component {coupling.slaves[i].name!r} offers no native get of its recorded {reader.kind}s"
    if not numba_available():
        return "numba is not installed"
    return ""


LOOPS = ("auto", "python", "compiled")
CHUNK_SECONDS = 0.05  # aim: the bar, interrupts and the timeout get control about this often [s]
FIRST_CHUNK = 1024    # steps of the first chunk
MAX_CHUNK = 2 ** 20   # steps per chunk at most (the chunk's signal values and rows are held in memory)


# What the rule of `choose` weighs (measured on this project's 2-core machine, idle; README "Speed and long runs"):
NUMBA_START_S = 0.6     # importing numba (0.4 s, scipy.linalg through its BLAS check included) and loading the
                        # cached kernel (0.2 s): what the first compiled run of a process pays before its first step [s]
PYTHON_STEP_S = 5e-6    # what the Python loop costs more than the compiled one per component per macro step [s]
                        # (native twins 10.8 against 0.18 us, pythonfmu 18.4 against 6.7 us per step of two components)
_PROCESS = {"python_s": 0.0, "expected_s": 0.0}  # Python-loop seconds paid so far, compiled-loop work announced


def expect_work(component_steps: int) -> None:
    """Announce work this process will run (component-steps: macro steps x components, summed over runs), e.g. a
    sweep before its runs: the runs of `loop='auto'` then take the compiled loop from the first one when it pays."""
    _PROCESS["expected_s"] += max(0, int(component_steps)) * PYTHON_STEP_S


def pays_off(component_steps: int) -> str:
    """'' when the compiled loop pays for its start-up on a run of `component_steps` (macro steps x components),
    else why the Python loop is quicker (one sentence). The rule, in this order: numba already loaded in this
    process (nothing left to pay); the Python loop's
    extra cost of this run plus what the Python loop already cost this process plus the work announced
    (expect_work) reaches NUMBA_START_S: pay the start-up once, as a ski rental (never more than twice the best
    choice over a process's runs)."""
    if "numba" in sys.modules:
        return ""
    extra = component_steps * PYTHON_STEP_S
    if extra + _PROCESS["python_s"] + _PROCESS["expected_s"] >= NUMBA_START_S:
        return ""
    return (f"{component_steps} component-steps cost the Python loop about {extra * 1e3:.1f} ms more, less than "
            f"numba's start-up ({NUMBA_START_S:g} s)")


def choose(mode: str, coupling, algorithm, signals, recorder, every: int, retry,
           n_steps: int | None = None) -> "CompiledLoop | None":
    """The compiled loop for this run, or None for the Python loop: mode 'python' always; 'compiled' when
    `unsupported` finds nothing ('compiled' without numba is refused: it was asked for explicitly); 'auto' as
    'compiled', and only where the run's n_steps macro steps make up for numba's start-up (`pays_off`; None:
    unknown, taken as paying). Both loops give the same results bit for bit, so the choice changes only the time."""
    if mode == "python":
        return None
    reason = unsupported(coupling, algorithm, retry, signals)
    if reason == "numba is not installed" and mode == "compiled":
        raise ValueError("loop = 'compiled' needs numba: pip install numba (or use loop = 'auto' or 'python')")
    if not reason and mode == "auto" and n_steps is not None:
        component_steps = n_steps * len(coupling.slaves)
        reason = pays_off(component_steps)
        if reason:
            _PROCESS["python_s"] += component_steps * PYTHON_STEP_S
    if not reason:
        try:
            _kernel()  # numba found (numba_available) but broken, e.g. built for another numpy: not a failed run
        except ImportError as error:
            if mode == "compiled":
                raise ValueError(f"loop = 'compiled' needs numba, which cannot be imported: {error}") from None
            reason = f"numba cannot be imported ({error})"
    return None if reason else CompiledLoop(coupling, algorithm, signals, recorder, every)


class CompiledLoop:
    """The arrays one run's compiled loop works on (KernelArrays), built once from the Coupling, the signals and
    the recorder."""

    def __init__(self, coupling, algorithm, signals, recorder, every: int):
        self.coupling, self.signals, self.recorder, self.every = coupling, signals, recorder, every
        slaves = coupling.slaves
        n = len(slaves)
        native = [s.native_calls() for s in slaves]
        out_vr, out_start, out_len = _flatten([a.value_references for a in coupling.outputs], np.uint32)
        in_vr, in_start, in_len = _flatten([a.value_references for a in coupling.inputs], np.uint32)
        wires = coupling.wiring
        w_start, w_len = _offsets([len(w) for w in wires])
        flat = [wire for w in wires for wire in w]
        multiples = np.array(coupling.multiples, dtype=np.int64)
        drives = signals.drives if signals else []
        sig_vr, sig_start, sig_len = _flatten([a.value_references for _, a, _ in drives], np.uint32)
        groups = coupling.record_groups
        drec_vr, drec_start, drec_len = _flatten([r.value_references for _, r in groups], np.uint32)
        self.sig_functions = [f for _, _, functions in drives for f in functions]
        self.arrays = KernelArrays(
            h=0.0, jacobi=isinstance(algorithm, Jacobi),
            exchange_after=bool(algorithm.exchanges_after_step),
            order=np.array(coupling.step_order, dtype=np.int64), settle=np.array(coupling.settle, dtype=np.int64),
            multiples=multiples, single_rate=bool(np.all(multiples == 1)),
            comps=np.array([c.component for c in native], dtype=np.int64),
            get_fn=np.array([c.get_real for c in native], dtype=np.int64),
            set_fn=np.array([c.set_real for c in native], dtype=np.int64),
            step_fn=np.array([c.do_step for c in native], dtype=np.int64),
            abi=np.array([c.abi for c in native], dtype=np.int64),
            step_out=np.array([c.step_out for c in native], dtype=np.int64),
            out_vr=out_vr, out_start=out_start, out_len=out_len, out_vals=np.zeros(max(1, len(out_vr))),
            fresh=np.zeros(n, dtype=np.int8),
            in_vr=in_vr, in_start=in_start, in_len=in_len, in_vals=np.zeros(max(1, len(in_vr))),
            w_start=w_start, w_len=w_len,
            w_j=np.array([w[0] for w in flat], dtype=np.int64), w_src=np.array([w[1] for w in flat], dtype=np.int64),
            w_slot=np.array([w[2] for w in flat], dtype=np.int64),
            w_gain=np.array([float(w[3]) for w in flat], dtype=np.float64),
            w_off=np.array([float(w[4]) for w in flat], dtype=np.float64),
            sig_slave=np.array([i for i, _, _ in drives], dtype=np.int64), sig_start=sig_start, sig_len=sig_len,
            sig_vr=sig_vr,
            rec_comp=np.array([-1 if i is None else i for i, _ in coupling.record_slots], dtype=np.int64),
            rec_slot=np.array([slot for _, slot in coupling.record_slots], dtype=np.int64),
            drec_comp=np.array([i for i, _ in groups], dtype=np.int64),
            drec_fn=np.array([_discrete_getter(native[i], r) for i, r in groups], dtype=np.int64),
            drec_start=drec_start, drec_len=drec_len, drec_vr=drec_vr,
            drec_vals=np.zeros(max(1, len(drec_vr)), dtype=np.int32),
            every=every, slave_time=np.zeros(n),
            due=np.ones(n, dtype=np.int64),  # which components step at the current macro step (all: single rate)
            stop=np.zeros(1, dtype=np.int8),  # StopFlag.mirror: 1 stops before the next step
            err=new_error_array())

    def again(self, signals, recorder) -> "CompiledLoop":
        """This loop for another run of the same instances and system shape (cosim.master.prepared_run): the
        fixed arrays kept, the per-run ones (values, times, flags, error) new, the run's signals and recorder."""
        a = self.arrays
        self.signals, self.recorder = signals, recorder
        drives = signals.drives if signals else []
        self.sig_functions = [f for _, _, functions in drives for f in functions]
        for array in (a.out_vals, a.fresh, a.in_vals, a.drec_vals, a.slave_time, a.stop):
            array.fill(0)  # in place: no row of an earlier run refers to these arrays
        a.due.fill(1)
        a.err[:] = new_error_array()
        return self

    def _load_state(self) -> None:
        """Copy the Python loop's view (fresh published values, slave times) into the arrays."""
        a, c = self.arrays, self.coupling
        for i, slave in enumerate(c.slaves):
            values = c.cached(i)
            a.fresh[i] = values is not None
            if values is not None:
                s = a.out_start[i]
                a.out_vals[s:s + a.out_len[i]] = values
            a.slave_time[i] = slave.time

    def store_state(self) -> None:
        """Copy the arrays' view (published values read since a step, slave times) back to the Coupling and the
        slaves, as the Python loop would leave them."""
        a, c = self.arrays, self.coupling
        for i, slave in enumerate(c.slaves):
            s = a.out_start[i]
            c.cache(i, a.out_vals[s:s + a.out_len[i]].tolist() if a.fresh[i] else None)
            slave.time = float(a.slave_time[i])

    def run(self, grid, n_steps: int, h: float, observers: Sequence, stop=None,
            stopped: Callable[[float], None] = lambda t: None, watch=None) -> None:
        """Take the macro steps 0 .. n_steps-1 of h [s]; rows go to the recorder, the observers (StepObserver:
        the progress bar, the user's) run between chunks. Failures raise the SimulationError the Python loop would
        raise, after the rows so far are kept. `stop` (a cosim.platform.interrupts.StopFlag) is seen before every
        step, as in the Python loop: the run then ends with stopped(t) at that step boundary t [s], which raises.
        `watch` (the run's StepWatch) names the component in (or last in) do_step while the kernel runs.

        A chunk starts at FIRST_CHUNK steps and doubles while one takes less than CHUNK_SECONDS / 2 (the
        observers get control about every CHUNK_SECONDS), up to MAX_CHUNK steps; it ends early at the first step
        an exact observer is due at. Where chunks end does not change any value."""
        a = self.arrays
        if a.h != h:  # (a new record of ~50 fields costs more than a short run's Python work)
            a = self.arrays = a._replace(h=float(h))
        if stop is not None:
            stop.mirror, a.stop[0] = a.stop, int(stop.stop)
        if watch is not None:
            watch.instance = _KernelStepping(self)
        kernel = _kernel()
        self._load_state()
        ticks = (grid.start_ticks, grid.step_ticks, grid.denominator) if exact_grid(grid, n_steps) else (0, 0, 0)
        no_times = np.zeros(1)
        exact = [o for o in observers if o.exact]
        chunk = FIRST_CHUNK
        n0 = 0
        while n0 < n_steps:
            started = time.perf_counter()
            n1 = min(n_steps, n0 + chunk)
            for observer in exact:  # end the chunk after the first step an observer is due at
                n1 = min(n1, (n0 // observer.every + 1) * observer.every)
            times = grid_times(grid, n0, n1) if self.sig_functions or not ticks[2] else no_times
            sig_vals = self._signal_values(times[1:] if a.exchange_after else times[:-1])  # when set
            rows = np.empty(((n1 - n0) // self.every + 1, 1 + len(a.rec_comp)))
            done = kernel(a, n0, n1, times, *ticks, sig_vals, rows)
            self.recorder.extend_rows(rows[:done])
            self.store_state()
            if a.err[ERR_CODE] == STOPPED:
                stopped(grid(int(a.err[ERR_STEP])))
                raise SimulationError(f"stopped at t = {grid(int(a.err[ERR_STEP]))!r} s")
            if a.err[ERR_CODE] != OK_CODE:
                self._raise()
            for observer in observers:
                if not observer.exact or n1 % observer.every == 0:
                    observer.observe(n1, grid(n1))
            if n1 - n0 == chunk and chunk < MAX_CHUNK and time.perf_counter() - started < CHUNK_SECONDS / 2:
                chunk *= 2
            n0 = n1

    def _signal_values(self, times: np.ndarray) -> np.ndarray:
        """Each signal at each grid point, the floats the Python loop's scalar calls give (cosim.master.signal_arrays)."""
        if not self.sig_functions:
            return np.zeros((len(times), 1))
        from cosim.master.signal_arrays import signal_on_grid  # loaded where a run has signals

        return np.column_stack([signal_on_grid(f, times) for f in self.sig_functions])

    def _raise(self) -> None:
        err = self.arrays.err
        code, i, status, index = (int(err[slot]) for slot in (ERR_CODE, ERR_COMPONENT, ERR_STATUS, ERR_INDEX))
        slave = self.coupling.slaves[i]
        if code == GET_FAILED:
            slave.native_failed("get_real", status)
        if code in (SET_FAILED, SIGNAL_SET_FAILED):
            slave.native_failed("set_real", status)
        if code == STEP_FAILED:
            slave.native_failed("do_step", status)
        if code == GET_DISCRETE_FAILED:
            slave.native_failed(f"get_{self.coupling.record_groups[index][1].kind.lower()}", status)
        name = self.coupling.outputs[i].names[index]
        raise SimulationError(f"{slave.name}.{name} is NaN at t = {slave.time!r} s")


class _KernelStepping:
    """What the run's StepWatch holds during a compiled run: the component in (or last in) do_step, read by a run's
    timeout from the kernel's arrays while the kernel runs."""

    def __init__(self, loop: CompiledLoop):
        self._loop = loop

    def _index(self) -> int:
        return int(self._loop.arrays.err[ERR_STEPPING])

    def __bool__(self) -> bool:
        return self._index() >= 0

    @property
    def time(self) -> float:
        return float(self._loop.arrays.slave_time[self._index()])

    def describe_stepping(self, t: float) -> str:
        return self._loop.coupling.slaves[self._index()].describe_stepping(t)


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


def _discrete_getter(native, reader) -> int:
    """The address of the NativeCalls getter of a record group's reader (kind 'Integer' or 'Boolean'; 0: none, also
    for the FMI 3.0 integers other than Int32 and for Float32: their `storage` says which they are)."""
    if getattr(reader, "storage", "Int32") != "Int32" and reader.kind != "Boolean":
        return 0
    return native.get_integer if reader.kind == "Integer" else native.get_boolean if reader.kind == "Boolean" else 0


def _offsets(lengths: list[int]) -> tuple[np.ndarray, np.ndarray]:
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]) if lengths else np.zeros(0)
    return starts.astype(np.int64), np.array(lengths, dtype=np.int64)


def _flatten(lists: list[list], dtype) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    starts, lengths = _offsets([len(x) for x in lists])
    flat = np.array([v for x in lists for v in x], dtype=dtype)
    return (flat if flat.size else np.zeros(1, dtype=dtype)), starts, lengths
