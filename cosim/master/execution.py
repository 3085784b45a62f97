"""Run a System: instantiate, initialize with outputs propagated through the connections, step on an integer
grid t_n = start_time + n*step (exact, see cosim.master.time_grid), record, hand the rows to the caller, then end
every instance whatever happened (bounded in time, cosim.master.instance_end)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from cosim.platform import instance_pool
from cosim.platform.did_you_mean import did_you_mean
from cosim.master.algorithms import ALGORITHM_NAMES, ALGORITHMS
from cosim.master.compiled_loop import LOOPS, choose as choose_loop
from cosim.master.coupling import Coupling, default_record
from cosim.master.event_points import (EventPoints, clock_events, event_options, splits_allowed,
                                       ticks_checked_before_run)
from cosim.platform.interrupts import Interrupted, run_flag
from cosim.master.manipulators import InputSignals
from cosim.master.observers import ProgressBar, Recorder, StepObserver
from cosim.master.observers.host_state import HostStateWatch
from cosim.master.rollback import DiscardRetry
from cosim.errors import ConfigurationError, PicklableError, SimulationError, TerminateRequest
from cosim.master.fmi import instantiate
from cosim.master.fmu_interface import FmuInstance, StepWatch
from cosim.master.instance_end import end_instances, end_seconds
from cosim.master.integrators import SOLVERS, SolverOptions
from cosim.master.system import System
from cosim.master.table_bound import bounded_table
from cosim.master.time_grid import TimeGrid, bounded_steps


@dataclass(frozen=True)
class SimulationConfig:
    """stop_time, start_time, step [s]; algorithm: a name of cosim.master.algorithms.ALGORITHMS ('gauss-seidel',
    'jacobi-exchange-after-step' as ecos and libcosim, 'jacobi-exchange-before-step' alias 'jacobi'); record every
    n-th macro step;
    progress: show a progress bar on runs longer than a second when stderr is a terminal; discard_retries: when
    an FMU discards a step, roll every component back and retake the step in up to 2**discard_retries substeps
    (0: stop with an error; needs FMUs that can get and set their state, and costs a state save per step);
    timeout: wall-clock limit of the run [s] (None: none), checked between macro steps and their pieces
    (RunTimeout names the component that was stepping when it passed);
    loop: 'auto' (the compiled loop of cosim.master.compiled_loop where it can run the system and pays for numba's
    start-up, compiled_loop.pays_off; else the Python loop),
    'python', or 'compiled' (wherever it can run the system, whatever the run's length; numba must be installed);
    all three give identical results;
    reuse_instances: take pythonfmu instances a previous run left healthy (reset) instead of instantiating, and
    leave this run's for the next (cosim.platform.instance_pool; results are identical, and repeated runs in one process
    allocate nothing new); PHD_COSIM_REUSE_INSTANCES=0 turns it off for the process;
    solver, rtol, atol, max_step, rk4_step: how model-exchange components are integrated between communication
    points (cosim.master.integrators.SolverOptions: 'cvode' as fmpy, rtol None: the FMU's default experiment's
    tolerance or 1e-5, atol None: rtol * nominal; 'rk4' / 'euler' fixed step in substeps of at most rk4_step [s],
    None: one per macro step); co-simulation components ignore them."""

    stop_time: float
    step: float
    start_time: float = 0.0
    algorithm: str = "gauss-seidel"
    record_every: int = 1
    progress: bool = True
    discard_retries: int = 0
    timeout: float | None = None
    loop: str = "auto"
    reuse_instances: bool = True
    solver: str = "cvode"
    rtol: float | None = None
    atol: float | None = None
    max_step: float | None = None
    rk4_step: float | None = None

    @property
    def solver_options(self) -> SolverOptions:
        """The options of model-exchange components' solver."""
        return SolverOptions(self.solver, self.rtol, self.atol, self.max_step, self.rk4_step)

    def steps(self) -> int:
        """Number of macro steps; the step must divide the simulated time. Checks every field."""
        for name in ("start_time", "stop_time", "step"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name} = {value!r} is not allowed; it must be a finite number")
        if not (self.step > 0.0):
            raise ValueError(f"step = {self.step!r} is not allowed; it must be > 0")
        if not self.stop_time > self.start_time:
            raise ValueError(f"stop_time = {self.stop_time!r} s is not allowed; it must be after start_time = "
                             f"{self.start_time!r} s")
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm = {self.algorithm!r} is not known"
                             f"{did_you_mean(self.algorithm, ALGORITHMS, parenthesized=True)}; "
                             f"choose one of {', '.join(ALGORITHM_NAMES)}")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise ValueError(f"record_every = {self.record_every!r} is not allowed; it must be an integer >= 1")
        if self.loop not in LOOPS:
            raise ValueError(f"loop = {self.loop!r} is not known; choose one of {', '.join(LOOPS)}")
        if not (isinstance(self.discard_retries, int) and 0 <= self.discard_retries <= 20):
            raise ValueError(f"discard_retries = {self.discard_retries!r} is not allowed; it must be an integer "
                             "from 0 to 20")
        if not isinstance(self.reuse_instances, bool):
            raise ValueError(f"reuse_instances = {self.reuse_instances!r} is not allowed; it must be True or False")
        if self.timeout is not None and not (isinstance(self.timeout, (int, float)) and 0 < self.timeout < math.inf):
            raise ValueError(f"timeout = {self.timeout!r} s is not allowed; it must be a number > 0")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver = {self.solver!r} is not known"
                             f"{did_you_mean(str(self.solver), SOLVERS, parenthesized=True)}; "
                             f"choose one of {', '.join(SOLVERS)}")
        problem = self.solver_options.problems()
        if problem:
            raise ValueError(problem)
        ratio = (self.stop_time - self.start_time) / self.step
        # absolute tolerance in steps (a relative one let stop 1e9, step 0.3 end at 999999999.9), but not below
        # the resolution of the float division itself (30 s / 1e-5 s is 2999999.9999999995)
        if math.isfinite(ratio) and (round(ratio) < 1 or abs(round(ratio) - ratio) > max(1e-9, 4 * math.ulp(ratio))):
            raise ValueError(f"step = {self.step!r} s does not divide stop_time - start_time = "
                             f"{self.stop_time - self.start_time!r} s into a whole number of steps")
        return round(bounded_steps(self.start_time, self.stop_time, self.step))  # at most MAX_STEPS


class SimulationResult(np.ndarray):
    """The recorded rows (a numpy structured array with a `time` column [s]); `events` lists what the master did
    besides plain steps (retried steps: time, step, substeps, reason). `units` ({column: unit}) and `discrete`
    (the columns whose variables change only at events) are filled by the front ends that read the FMUs'
    model descriptions (cosim.simulate); every view keeps them: rows sliced, a column, a selection of columns."""

    _ATTRIBUTES = ("events", "units", "discrete")

    def __array_finalize__(self, obj):
        self.events = getattr(obj, "events", [])
        self.units = getattr(obj, "units", {})
        self.discrete = getattr(obj, "discrete", ())

    def __reduce__(self):
        """Pickled (multiprocessing, dask, a notebook's cache) with its events, units and discrete columns."""
        rebuild, arguments, state = super().__reduce__()
        return rebuild, arguments, (state, {name: getattr(self, name) for name in self._ATTRIBUTES})

    def __setstate__(self, state):
        array_state, attributes = state
        super().__setstate__(array_state)
        for name, value in attributes.items():
            setattr(self, name, value)


class PartialResultError(PicklableError, SimulationError):
    """A run stopped early; `result` holds every row recorded before the failure."""

    def __init__(self, message: str, result: np.ndarray):
        super().__init__(message)
        self.result = result


def simulate(system: System, config: SimulationConfig, observers: Sequence[StepObserver] = (),
             keep: Callable[[np.ndarray, BaseException | None], None] | None = None) -> SimulationResult:
    """Run `system` and return its recorded variables as a structured array with a `time` column [s]. `observers`
    (e.g. Observer(every, function)) are called after the recorder and the progress bar (cosim.master.observers).

    SIGINT/SIGTERM (cosim.platform.interrupts) and config.timeout stop the run between macro steps (or between the
    pieces of a step split at events): Interrupted or RunTimeout carries the rows recorded so far.

    keep(rows, error) is called before any instance ends (its terminate and free run FMU code that may crash
    or hang): with the result and None, or with the rows so far and the Interrupted or PartialResultError
    about to be raised; a front end writes its results there. The instances then end bounded in time
    (cosim.master.instance_end): one that does not return is left behind and listed by instance_end.stuck()."""
    n_steps = config.steps()
    end_seconds()  # PHD_COSIM_END_SECONDS checked before any work
    slaves: list[FmuInstance] = []
    try:
        result = _run(system, config, observers, n_steps, slaves)
    except (Interrupted, PartialResultError) as error:
        if keep is not None:
            keep(error.result if error.result is not None else np.empty(0), error)
        raise
    else:
        if keep is not None:
            keep(result, None)
        return result
    finally:
        end_instances(slaves)


def _run(system: System, config: SimulationConfig, observers, n_steps: int, slaves: list) -> SimulationResult:
    """simulate's run, its instances left in `slaves` for the caller to end."""
    reuse = instance_pool.reuse_enabled(config.reuse_instances)  # checks PHD_COSIM_REUSE_INSTANCES before any work
    instance_pool.trusted_identifiers()  # and PHD_COSIM_TRUST_RESET
    algorithm = ALGORITHMS[config.algorithm]()
    recorder = None
    watch = StepWatch()  # which component is stepping, for the timeout's message
    with run_flag(config.timeout, watch.describe) as stop:
        try:
            ticks_checked_before_run(system, config.step, config.start_time, config.stop_time, n_steps)  # no instance
            # (a tick off the grid that cannot be split, too many communication points, clock connections in a cycle)
            coupling, signals, names = _initialize(system, config.start_time, n_steps, slaves, reuse, watch,
                                                   algorithm, config.record_every, config.step,
                                                   config.solver_options)
            recorder = Recorder(coupling, names, config.record_every)
            recorder.sample(config.start_time)
            retry = DiscardRetry(slaves, coupling, config.discard_retries) if config.discard_retries else None
            for slave in slaves:  # noSetFMUStatePriorToCurrentPoint: true only when no rollback can follow
                slave.no_prior_state = 0 if retry else 1

            grid = TimeGrid(config.start_time, config.step)
            compiled = choose_loop(config.loop, coupling, algorithm, signals, recorder, config.record_every, retry,
                                   n_steps)
            with ProgressBar(n_steps, config.progress) as bar:
                take_macro_steps(grid, n_steps, config.step, coupling, signals, algorithm, recorder, retry, compiled,
                                 stop, watch, [HostStateWatch(), bar, *observers])
            result = recorder.result().view(SimulationResult)
            result.events = (retry.events if retry else []) + clock_events(slaves)
            return result
        except TerminateRequest as request:  # the model's normal end: the rows so far and the values at its end
            return terminated_result(recorder, retry, request, clock_events(slaves))
        except (ConfigurationError, PartialResultError):
            raise
        except SimulationError as error:
            raise PartialResultError(str(error), _rows_so_far(recorder)) from error
        finally:
            watch.instance = None


def take_macro_steps(grid: TimeGrid, n_steps: int, h: float, coupling: Coupling, signals, algorithm, recorder,
                     retry, compiled, stop, watch: StepWatch, watchers: Sequence) -> None:
    """Macro steps 0 .. n_steps-1 of h [s] on `grid`: in the compiled loop when `compiled` (a CompiledLoop; it
    records by itself), else in the Python loop (signals, the algorithm's step or the discard retry, then the
    recorder and the `watchers`, StepObservers, after each step). `stop` (StopFlag) is seen before every step and
    ends the run at that step boundary (Interrupted or RunTimeout). Components in Event Mode may need
    communication points inside a macro step (cosim.master.event_points): the step is then taken in pieces, the
    observers still called at t_{n+1} only; `stop` is seen between the pieces too (the run ends at that piece's
    boundary, the rows so far those of the grid). The grid's points and the clocks' ticks are at most MAX_STEPS
    (the intervals known after initialization: refused here, before the first step)."""
    signals_after = algorithm.exchanges_after_step  # signals set with the inputs: after the step

    def take(n: int, t: float, step: float, t_end: float) -> None:
        if signals and not signals_after:
            signals.apply(t, coupling)
        algorithm.step(coupling, n, t, step)
        if signals and signals_after:
            signals.apply(t_end, coupling)

    points = None if compiled else EventPoints.of(coupling, h, signals, grid(0), grid(n_steps), n_steps)
    if points:  # (compiled: no component in Event Mode)
        take = points.splitting(take, between=lambda t: _stopped(stop, recorder, t) if stop.stop else None)
    if compiled:  # the same steps, compiled; then the Python loop below has nothing left to do
        compiled.run(grid, n_steps, h, watchers, stop, stopped=lambda t: _stopped(stop, recorder, t), watch=watch)
    plain = algorithm.step if not (retry or signals or points) else None  # the common case, one call less per step
    t_next = grid(0)
    after_step = [(o.every, o.observe) for o in [recorder, *watchers]]
    for n in range(0 if compiled else n_steps):  # manipulators, algorithm, observers; t from n
        t, t_next = t_next, grid(n + 1)
        if stop.stop:  # a signal or the timeout, seen between macro steps (and between a split step's pieces)
            _stopped(stop, recorder, t)
        if plain:
            plain(coupling, n, t, h)
        elif retry:
            retry.step(take, n, t, h, t_next)
        else:
            take(n, t, h, t_next)
        done = n + 1
        for every, observe in after_step:
            if done % every == 0:
                observe(done, t_next)


def terminated_result(recorder: Recorder, retry, request: TerminateRequest, clocks=()) -> SimulationResult:
    """The result of a run an FMU ended (TerminateRequest): the rows so far, the values at its end (_record_end), and
    the retried steps' events, the output clocks' ticks (`clocks`), then the request's."""
    if recorder is not None:
        _record_end(recorder, recorder.coupling, request)
    result = recorder.result().view(SimulationResult)
    result.events = (retry.events if retry else []) + list(clocks) + [request.event()]
    return result


def _record_end(recorder: Recorder, coupling: Coupling, request: TerminateRequest) -> None:
    """The last row of a run an FMU ended, as fmpy records it: every recorded variable read after the request (the
    standard allows reading then), labelled with the last time the FMU reached (request.end_time [s]). The
    terminating component's values are those at that time; in a system, a component that stepped before it in that
    macro step holds its values at the step's end, one that had not yet stepped those at its start. No row when that
    time is not after the last row's (the FMU made no progress), or when the values cannot be read (request.last_row
    then says why; the rows so far stay the result)."""
    last = recorder.last_time()
    if last is not None and not request.end_time > last:
        return
    for i in range(len(coupling.slaves)):
        coupling.mark_stepped(i)  # read everything again: the terminating component's values changed
    try:
        recorder.sample(request.end_time)
    except SimulationError as error:
        request.last_row = f"the values at t = {request.end_time!r} s could not be read: {error}"


class RunTimeout(PartialResultError):
    """The run passed SimulationConfig.timeout; `result` holds the rows recorded so far."""


def _stopped(stop, recorder: Recorder, t: float) -> None:
    """Raise Interrupted (a signal) or RunTimeout (the wall-clock limit) at the step boundary t [s]."""
    if stop.signum is not None:
        raise Interrupted(stop.signum, _rows_so_far(recorder), t)
    raise RunTimeout(f"{stop.reason}; stopped at t = {t!r} s", _rows_so_far(recorder))


def _rows_so_far(recorder) -> np.ndarray:
    """The recorded rows for an error report; never raises, so the original cause stays the message."""
    try:
        return recorder.result() if recorder else np.empty(0)
    except Exception:  # noqa: BLE001 - the error being reported matters more
        return np.empty(0)


def plan_components(system: System, n_steps: int, slaves: list[FmuInstance], reuse: bool = True,
                    watch: StepWatch | None = None, algorithm_name: str = "gauss-seidel",
                    record_every: int | None = None, step: float = 0.0, solver: SolverOptions | None = None):
    """Instantiate every component into `slaves` (so the caller frees them whatever happens), each through the
    interface it asks for (Component.interface; model exchange integrated with `solver`), reporting its steps to
    `watch`, bound the table (record_every not None), plan the coupling and check the system against the FMUs.
    Returns (coupling, InputSignals, recorded names)."""
    early_return = splits_allowed(system)  # FMUs with output clocks may return early only where steps split
    for component in system.components:
        slaves.append(instantiate(component.name, component.fmu, reuse, component.interface, solver,
                                  **event_options(component, early_return)))
        if watch is not None:
            slaves[-1].watch = watch
    names = list(system.record) or [n for s in slaves for n in default_record(s.name, s.variables.values())]
    if record_every is not None:  # before the coupling is planned and any instance initializes
        bounded_table(n_steps, record_every, len(names), step)
    coupling = Coupling(system, slaves, names, algorithm_name)
    for component in system.components:
        if n_steps % component.step_multiple:
            raise ConfigurationError(f"component {component.name}: step_multiple = {component.step_multiple} does "
                                     f"not divide the {n_steps} macro steps")
    return coupling, InputSignals(slaves, system.signals, coupling.connected_inputs), names


def _initialize(system: System, t0: float, n_steps: int, slaves: list[FmuInstance], reuse: bool = True,
                watch: StepWatch | None = None, algorithm=None, record_every: int | None = None, step: float = 0.0,
                solver: SolverOptions | None = None):
    """plan_components, then initialize: start values and signals at t0, then the algorithm propagates the initial
    values and lets each instance leave initialization (cosim.master.initialization; None: Gauss-Seidel's way).
    Returns (coupling, signals, recorded names)."""
    coupling, signals, names = plan_components(system, n_steps, slaves, reuse, watch,
                                               getattr(algorithm, "name", "gauss-seidel"), record_every, step, solver)
    for slave, component in zip(slaves, system.components):
        slave.enter_initialization(t0)
        slave.set_start_values(component.start_values)
    signals.apply(t0, coupling, initial=True)
    (algorithm or ALGORITHMS["gauss-seidel"]()).initialize(coupling)
    return coupling, signals, names
