"""Runs of one system shape that change only values, paying once what is the same for every run.

`PreparedSystem(system, config)` runs the system like cosim.master.execution.simulate, with the start values and
signal functions of each run given to `run(...)`. Between runs it keeps its instances (terminated and reset with
the FMU interface's reset, cosim.master.fmi: FmuSlave.recycle), the Coupling (dependency order, value references, wiring), the time
grid and the compiled loop's arrays (cosim.master.compiled_loop.CompiledLoop.again); each run then only sets up the
experiment, sets its start values, initializes and steps. Every rule of simulate holds: keep(rows, error) before any
instance ends, interrupts and the timeout stop within a step, the end is bounded (cosim.master.instance_end). A run
that fails (or is interrupted) ends its instances as simulate does, and the next run starts from fresh ones; an
instance whose reset is not trusted (cosim.platform.instance_pool.reset_trusted) or that returned Discard, Error or
Fatal is freed, never run again. Results equal simulate's bit for bit (tests/master/test_prepared_runs_equal_fresh_runs).
From the second run on, a system of this project's native twins starts its runs in compiled code
(cosim.master.compiled_start: the same calls in the same order).
"""
from __future__ import annotations

import atexit
import contextlib
import os
import time
import weakref
from collections import Counter
from dataclasses import replace
from typing import Callable

import numpy as np

from cosim.errors import ConfigurationError, SimulationError, TerminateRequest
from cosim.master.algorithms import ALGORITHMS
from cosim.master.compiled_loop import choose as choose_loop
from cosim.master.compiled_start import CompiledStart
from cosim.master.event_points import clock_events, ticks_checked_before_run
from cosim.master.execution import (PartialResultError, SimulationConfig, SimulationResult, _rows_so_far,
                                    plan_components, take_macro_steps, terminated_result)
from cosim.master.fmu_interface import StepWatch
from cosim.master.instance_end import deferred_count, end_instances, end_seconds
from cosim.master.observers import ProgressBar, Recorder
from cosim.master.observers.host_state import HostStateWatch
from cosim.master.rollback import DiscardRetry
from cosim.master.system import System
from cosim.master.time_grid import TimeGrid
from cosim.platform import instance_pool
from cosim.platform.fmpy_logging import logging_callbacks
from cosim.platform.interrupts import Interrupted, run_flag

_LIVE: "weakref.WeakSet[PreparedSystem]" = weakref.WeakSet()  # their instances are freed at interpreter exit
PHASES = ("instances", "initialize", "step", "record", "keep", "end")
_SPENT: Counter = Counter()  # phase -> seconds spent in this process's prepared runs (perf_counter), and "runs"


def time_spent(clear: bool = False) -> dict[str, float]:
    """Where this process's prepared runs spent their time [s]: instances (instantiate and plan: a fresh run only),
    initialize (setup, start values, initialization, first row), step (the macro steps, their rows written), record
    (the rows made the result table), keep (the caller's keep: a sweep's metrics), end (terminate and reset, or
    free); "runs" counts the runs. clear: start counting again."""
    spent = dict(_SPENT)
    if clear:
        _SPENT.clear()
    return spent


class PreparedSystem:
    """`system` (its components' FMUs, connections, recorded variables and signal inputs: the shape) under `config`;
    run(...) any number of times with other start values and signal functions."""

    def __init__(self, system: System, config: SimulationConfig):
        self.system, self.config = system, config
        self.n_steps = config.steps()  # every field checked before any work
        self.grid = TimeGrid(config.start_time, config.step)
        self.signal_inputs = tuple(system.signals)
        self._slaves: list = []       # the instances held between runs (reset), empty when the next run is fresh
        self._shape = None            # (coupling, signals, names, compiled loop) planned for _slaves
        self._stamps: list[float] = []  # perf_counter at the phases of the run under way (time_spent)
        _LIVE.add(self)

    def run(self, start_values: dict | None = None, signals: dict | None = None,
            keep: Callable[[np.ndarray, BaseException | None], None] | None = None) -> SimulationResult:
        """One run: `start_values` {component: {variable: value}} replaces those components' start values (the
        others keep the system's), `signals` {input: signal} replaces the system's signals (the same inputs, in the
        same order); keep(rows, error) as for simulate. Returns the recorded rows (SimulationResult)."""
        end_seconds()  # PHD_COSIM_END_SECONDS checked before any work
        reuse = instance_pool.reuse_enabled(self.config.reuse_instances)
        instance_pool.trusted_identifiers()  # PHD_COSIM_TRUST_RESET checked too
        compiled_starts_enabled()  # and PHD_COSIM_COMPILED_STARTS
        signals = dict(self.system.signals if signals is None else signals)
        if tuple(signals) != self.signal_inputs:
            raise ValueError(f"signals on {', '.join(signals) or 'no input'}: this prepared system drives "
                             f"{', '.join(self.signal_inputs) or 'no input'} (in that order)")
        starts = [dict(c.start_values) if c.name not in (start_values or {}) else dict(start_values[c.name])
                  for c in self.system.components]
        stamps = self._stamps = [time.perf_counter()]
        try:
            try:
                result = self._run(starts, signals, reuse)
            except _StartFailed:  # in compiled code: the instances are in doubt; fresh ones say what failed
                self.close()
                stamps[1:] = []
                result = self._run(starts, signals, reuse)
        except BaseException as error:
            self._drop(error, keep)
            raise
        try:
            if keep is not None:
                keep(result, None)
        except BaseException:
            self.close()  # the caller's failure: the instances end as after any run, none held
            raise
        stamps.append(time.perf_counter())
        self._recycle()
        stamps.append(time.perf_counter())
        if len(stamps) == len(PHASES) + 1:
            for phase, start, end in zip(PHASES, stamps, stamps[1:]):
                _SPENT[phase] += end - start
            _SPENT["runs"] += 1
        return result

    def close(self) -> None:
        """Free the instances held (bounded as every end)."""
        held, self._slaves, self._shape = self._slaves, [], None
        for slave in held:
            slave.reuse = False
        end_instances(held)

    def _drop(self, error: BaseException, keep) -> None:
        """After a failed or interrupted run: its rows kept (Interrupted, PartialResultError), then every instance
        ended as simulate ends them, none run again."""
        try:
            if keep is not None and isinstance(error, (Interrupted, PartialResultError)):
                keep(error.result if error.result is not None else np.empty(0), error)
        finally:
            held, self._slaves, self._shape = self._slaves, [], None
            for slave in held:
                slave.reuse = False
            end_instances(held)

    def _recycle(self) -> None:
        """After a run whose rows are kept: each instance terminated and reset on the end worker (bounded; this
        project's native twins, whose end cannot block, in this thread: end_instances); all kept when every one came
        back reset, else all freed (the next run instantiates and plans again)."""
        held = self._slaves
        recycling = [_Recycling(slave) for slave in held]
        twins = all(r.ends_promptly for r in recycling)  # ended in this thread by end_instances
        stuck = end_instances(recycling, keep_deferred=deferred_count() if twins else 0)
        if twins and deferred_count():  # a dry run's instances end after this run's rows, as with simulate
            end_instances([])  # (one stuck there is its own line; the held instances are reset)
        if stuck or not all(r.reset for r in recycling):
            self._slaves, self._shape = [], None
            for slave in held:
                slave.reuse = False
            if not stuck:
                end_instances(held)

    def _prepare(self, signals: dict, reuse: bool, algorithm) -> None:
        """Instantiate every component and plan the coupling, the signals and the loop (as simulate does)."""
        ticks_checked_before_run(self.system, self.config.step, self.config.start_time, self.config.stop_time,
                                 self.n_steps)
        planned = plan_components(replace(self.system, signals=signals), self.n_steps, self._slaves, reuse, None,
                                  algorithm.name, self.config.record_every, self.config.step,
                                  self.config.solver_options)
        self._shape = [*planned, None, None]  # + the compiled loop and the compiled start, chosen on the first run

    def _run(self, starts: list[dict], signals: dict, reuse: bool) -> SimulationResult:
        config, n_steps = self.config, self.n_steps
        algorithm = ALGORITHMS[config.algorithm]()
        recorder = retry = None
        watch = StepWatch()
        with run_flag(config.timeout, watch.describe) as stop:
            try:
                if self._shape is None:
                    self._prepare(signals, reuse, algorithm)
                    fresh = True
                else:
                    fresh = False
                    for slave in self._slaves:  # its messages come here again (another system may use the name)
                        logging_callbacks(slave.name, slave.log)
                coupling, inputs, names, compiled, start = self._shape
                slaves = self._slaves
                self._stamps.append(time.perf_counter())
                if not fresh:
                    coupling.forget_values()
                    inputs.replace_signals(signals)
                for slave in slaves:
                    slave.watch = watch
                recorder = Recorder(coupling, names, config.record_every)
                if start is None or not self._start_compiled(start, compiled, inputs, recorder, starts):
                    for slave, values in zip(slaves, starts):
                        slave.enter_initialization(config.start_time)
                        slave.set_start_values(values)
                    inputs.apply(config.start_time, coupling, initial=True)
                    algorithm.initialize(coupling)
                    recorder.sample(config.start_time)
                    if not fresh and compiled is not None:
                        compiled = compiled.again(inputs, recorder)
                retry = DiscardRetry(slaves, coupling, config.discard_retries) if config.discard_retries else None
                for slave in slaves:
                    slave.no_prior_state = 0 if retry else 1
                if fresh:
                    compiled = choose_loop(config.loop, coupling, algorithm, inputs, recorder, config.record_every,
                                           retry)
                    self._shape[3] = compiled
                    if retry is None and compiled is not None and compiled_starts_enabled():
                        self._shape[4] = CompiledStart.for_shape(coupling, algorithm, inputs, compiled)
                self._stamps.append(time.perf_counter())
                self._step(coupling, inputs, algorithm, recorder, retry, compiled, stop, watch, n_steps)
                self._stamps.append(time.perf_counter())
                result = recorder.result().view(SimulationResult)
                result.events = (retry.events if retry else []) + clock_events(slaves)
                self._stamps.append(time.perf_counter())
                return result
            except TerminateRequest as request:
                result = terminated_result(recorder, retry, request, clock_events(self._slaves))
                for slave in self._slaves:
                    slave.reuse = False  # the model ended itself: fresh instances for the next run
                return result
            except (ConfigurationError, PartialResultError):
                raise
            except SimulationError as error:
                raise PartialResultError(str(error), _rows_so_far(recorder)) from error
            finally:
                watch.instance = None

    def _start_compiled(self, start: CompiledStart, compiled, inputs, recorder, starts: list[dict]) -> bool:
        """The run's start by `start` (cosim.master.compiled_start): True when it started there, False when these
        start values go through Python (nothing called yet); _StartFailed when a call failed."""
        compiled.again(inputs, recorder)
        row = start.run(starts, self.config.start_time)
        if row is None:
            return False
        if row is False:
            for slave in self._slaves:
                slave.reuse = False  # in doubt: never run again
            raise _StartFailed()
        compiled.store_state()  # the Python view (published values read, times) as the Python start leaves it
        recorder.extend_rows(row)
        COMPILED_STARTS[0] += 1
        return True

    def _step(self, coupling, inputs, algorithm, recorder, retry, compiled, stop, watch, n_steps: int) -> None:
        """The macro steps, as simulate takes them (the compiled loop, or the Python loop)."""
        with ProgressBar(n_steps, True) if self.config.progress else contextlib.nullcontext() as bar:
            watchers = [bar] if bar else []  # no tqdm made for a sweep's run
            if not all(getattr(slave, "leaves_host_alone", False) for slave in coupling.slaves):
                watchers.insert(0, HostStateWatch())  # (this project's native twins change nothing of the host)
            take_macro_steps(self.grid, n_steps, self.config.step, coupling, inputs, algorithm, recorder, retry,
                             compiled, stop, watch, watchers)


class _StartFailed(Exception):
    """A compiled start's call failed: the run starts again on fresh instances through Python."""


COMPILED_STARTS = [0]  # runs of this process started in compiled code (tests see that the path ran)
COMPILED_STARTS_ENV = "PHD_COSIM_COMPILED_STARTS"


def compiled_starts_enabled() -> bool:
    """Whether prepared runs may start in compiled code: PHD_COSIM_COMPILED_STARTS unset or 1; 0 starts every run
    through Python (for comparison); ValueError names the variable for anything else."""
    value = os.environ.get(COMPILED_STARTS_ENV, "1").strip()
    if value not in ("0", "1"):
        raise ValueError(f"environment variable {COMPILED_STARTS_ENV} = {value!r} is not allowed; use 1 or 0")
    return value == "1"


class _Recycling:
    """What the end worker ends for a held instance: its recycle() (terminate, reset), named as its calls are."""

    def __init__(self, slave):
        self.slave, self.name, self.reset = slave, slave.name, False

    @property
    def ending(self) -> str:
        return self.slave.ending

    @property
    def ends_promptly(self) -> bool:
        """This project's C twin: end_instances ends it in the caller's thread."""
        return getattr(self.slave, "ends_promptly", False)

    def free(self) -> None:
        self.reset = self.slave.recycle()


@atexit.register
def _close_all() -> None:
    for prepared in list(_LIVE):
        try:
            prepared.close()
        except Exception:  # noqa: BLE001 - the others still end
            pass


__all__ = ["PHASES", "PreparedSystem", "time_spent"]
