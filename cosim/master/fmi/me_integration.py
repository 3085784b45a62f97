"""What the model-exchange adapters of both FMI versions share (fmi2_me for FMI 2.0, fmi3_me for FMI 3.0): the
master integrates the component's continuous states itself, as a co-simulation component of the run (as OMSimulator
does), with a solver of cosim.master.integrators ('cvode' as fmpy, 'dopri5' adaptive Runge-Kutta, 'rk4' fixed step
and bit-reproducible, 'euler').

do_step(t, h) integrates from t to t + h with the inputs as last set (held over the macro step: contract 3 of the
model-exchange pieces, README "Model exchange"), and handles on the way
- time events: the FMU's nextEventTime te; te within 1e-9 * h of the step's end is taken at the step's end
  (no sliver step); otherwise the solver integrates to te exactly and the event is handled there;
- state events: an event indicator changes sign (z > 0 against z <= 0): the solver locates the crossing (CVode:
  its rootfinding, to 100 * unit roundoff * (|t| + |h|); dopri5/rk4/euler: bisection of the step, the event placed
  at most 1e-10 s after the discrete solution's crossing) and the event is handled there;
- step events: the FMU's completed-integrator-step call (when the FMU needs it) asks for event mode after a solver
  step, and at a step's start after inputs were set (so an event that setting an input schedules, which an FMU can
  announce in event mode only, is handled at the communication point, not after the first substep);
- event iteration: enter event mode, update the discrete states until no new ones are needed, at most
  MAX_EVENT_ITERATIONS passes (else SimulationError 'event iteration did not converge'), enter continuous-time
  mode, the states read back from the FMU; terminateSimulation raises TerminateRequest.
Outputs are read by the master at the step's end, after its events.

The version's adapter (a subclass of IntegratedModel and of its version's co-simulation adapter) names its FMI
functions in two tables: RAW (key -> C function name, its argument types after the instance: called straight into
the binary) for the solver's hot path, and CALLS (key -> C function name, fmpy method name) for the mode changes
and FMU states. The instance is never pooled: recycle() frees it, and a prepared run instantiates it again. The
compiled loop has no native calls to make for it (native_calls() is None): a system with an ME component runs the
Python loop, with the same result.
"""
from __future__ import annotations

import ctypes
import math

import numpy as np

from cosim.errors import ConfigurationError, SimulationError, TerminateRequest
from cosim.master.fmu_interface import Discretes
from cosim.master.integrators import SolverFailure, SolverOptions, make_integrator

MAX_EVENT_ITERATIONS = 100  # discrete-state update passes of one event at most
TIME_EVENT_SNAP = 1e-9      # a time event within this fraction of the macro step of its end is taken there
DEFAULT_RTOL = 1e-5         # CVode's relative tolerance when neither the run nor the FMU's default experiment says
DOUBLE_P = ctypes.POINTER(ctypes.c_double)
STATE_FUNCTION = [ctypes.c_void_p, DOUBLE_P, ctypes.c_size_t]  # (instance, values, n): the RAW entries but two


class IntegratedModel:
    """The model-exchange component: mixed in before the version's co-simulation adapter (whose __init__ loads and
    instantiates the FMU's ModelExchange interface through the hooks _interface_of and _load)."""

    KIND = "model-exchange"
    RAW: dict = {}    # set_time, set_x, get_x, get_dx, get_z, nominals, completed -> (C name, argtypes)
    CALLS: dict = {}  # exit_initialization, enter_event, update, enter_continuous, get/set/free_state -> names
    BOOLEAN = ctypes.c_int  # the C type of the completed-integrator-step call's two flags

    def _setup_integration(self, solver: SolverOptions) -> None:
        """The adapter's own state, after the FMU was instantiated (solver: checked SolverOptions)."""
        self.options = solver
        self.nx = int(self.md.numberOfContinuousStates or 0)
        self.nz = int(self.md.numberOfEventIndicators or 0)
        self.x, self.z = np.zeros(self.nx), np.zeros(self.nz)  # the FMU's states and indicators now
        self._xs, self._dx, self._zs = np.zeros(max(1, self.nx)), np.zeros(max(1, self.nx)), np.zeros(max(1, self.nz))
        self._pxs, self._pdx, self._pzs = (a.ctypes.data_as(DOUBLE_P) for a in (self._xs, self._dx, self._zs))
        self.state_names = state_names(self.md, self.nx)
        self.next_event = math.inf  # the FMU's nextEventTime [s] (inf: none)
        self.event_mode = False     # in event mode (entered, not yet left for continuous-time mode)
        self.integrator = None
        self.restart_solver = True  # the solver must start afresh from the FMU's states (events, restores, inputs)
        self.inputs_changed = False  # Real inputs were set since the last step (asked about at the step's start)
        self.events = 0             # events handled (time, state and step events), for tests and reports
        experiment = self.md.defaultExperiment
        tolerance = getattr(experiment, "tolerance", None) if experiment is not None else None
        self.rtol_default = float(tolerance) if tolerance else DEFAULT_RTOL

    @staticmethod
    def _checked_options(name: str, solver: SolverOptions | None) -> SolverOptions:
        options = solver or SolverOptions()
        problem = options.problems()
        if problem:
            raise ConfigurationError(f"component {name!r}: {problem}")
        return options

    # --- the hooks of the co-simulation adapter
    @staticmethod
    def _interface_of(md):
        return md.modelExchange

    def _reuse_allowed(self, reuse: bool) -> bool:
        return False

    def _bind_raw(self, dll) -> None:
        """The RAW functions straight from the binary."""
        self._raw = {}
        for key, (function, argtypes) in self.RAW.items():
            f = ctypes.CFUNCTYPE(ctypes.c_int, *argtypes)(ctypes.cast(getattr(dll, function), ctypes.c_void_p).value)
            self._raw[key] = (function, f)
        self._enter, self._terminate = self.BOOLEAN(0), self.BOOLEAN(0)

    def _fmi(self, key: str, *args):
        """The CALLS function `key` through fmpy, its status checked (SimulationError, DiscardError)."""
        function, method = self.CALLS[key]
        return self._call(function, getattr(self.fmu, method), *args)

    def native_calls(self):
        """None: the compiled loop cannot integrate a model-exchange component (it runs the Python loop)."""
        return None

    def native_start_calls(self):
        """None: a model-exchange run starts through the Python calls (its integrator starts with it)."""
        return None

    def describe_stepping(self, t: float) -> str:
        solver = self.integrator.name if self.integrator else self.options.solver
        return f"component {self.name!r} was stepping (model exchange, {solver}, from t = {t!r} s)"

    @property
    def can_vary_step(self) -> bool:
        return True  # the master integrates any span

    # --- raw calls with their statuses checked
    def _raw_call(self, key: str, *args) -> None:
        function, f = self._raw[key]
        status = f(self.component, *args)
        if status > 1:
            self.fail(function, status)

    def set_continuous(self, t: float, x) -> None:
        """Set the FMU's time t [s], then (when the model has states) its states x."""
        self._raw_call("set_time", t)
        if self.nx:
            self._xs[:] = x
            self._raw_call("set_x", self._pxs, self.nx)
            self.x[:] = x

    def states(self) -> np.ndarray:
        return self.x.copy()

    def indicators_now(self) -> np.ndarray:
        return self.z.copy()

    def nominals(self) -> np.ndarray:
        self._raw_call("nominals", self._pdx, self.nx)
        values = self._dx[: self.nx].copy()
        return np.where(values > 0.0, values, 1.0)

    def derivatives(self, t: float, x: np.ndarray) -> np.ndarray:
        """dx/dt at time t [s] and states x (set in the FMU), checked to be finite."""
        self._raw_call("set_time", t)
        self._xs[:] = x
        self._raw_call("set_x", self._pxs, self.nx)
        self._raw_call("get_dx", self._pdx, self.nx)
        dx = self._dx[: self.nx].copy()
        if not np.all(np.isfinite(dx)):
            self._not_finite("derivative", dx, t)
        return dx

    def derivatives_into(self, t: float, x_pointer, dx_pointer) -> None:
        """derivatives with the states read from and the derivatives written to C arrays of nx doubles."""
        self._raw_call("set_time", t)
        self._raw_call("set_x", x_pointer, self.nx)
        self._raw_call("get_dx", dx_pointer, self.nx)
        dx = np.ctypeslib.as_array(dx_pointer, (self.nx,))
        if not np.all(np.isfinite(dx)):
            self._not_finite("derivative", dx, t)

    def indicators(self, t: float, x: np.ndarray) -> np.ndarray:
        """The event indicators at time t [s] and states x (set in the FMU), checked to be finite."""
        self.set_continuous(t, x)
        return self._read_indicators(t)

    def indicators_into(self, t: float, x_pointer, z_pointer) -> None:
        self._raw_call("set_time", t)
        if self.nx:
            self._raw_call("set_x", x_pointer, self.nx)
        if self.nz:
            self._raw_call("get_z", z_pointer, self.nz)
            z = np.ctypeslib.as_array(z_pointer, (self.nz,))
            if not np.all(np.isfinite(z)):
                self._not_finite("event indicator", z, t)

    def _read_indicators(self, t: float) -> np.ndarray:
        if not self.nz:
            return self.z.copy()
        self._raw_call("get_z", self._pzs, self.nz)
        z = self._zs[: self.nz].copy()
        if not np.all(np.isfinite(z)):
            self._not_finite("event indicator", z, t)
        return z

    def _not_finite(self, what: str, values: np.ndarray, t: float) -> None:
        i = int(np.flatnonzero(~np.isfinite(values))[0])
        named = f"derivative der({self.state_names[i]})" if what == "derivative" else f"event indicator {i}"
        self.broken = True  # its states are no longer meaningful: nothing but freeing follows
        raise SimulationError(f"{self.name}: {named} is {float(values[i])!r} at t = {float(t)!r} s")

    def completed_step(self) -> bool:
        """The completed-integrator-step call when the FMU needs it: True when it asks for event mode;
        TerminateRequest when it asks to end the simulation."""
        if not self.interface.needsCompletedIntegratorStep:
            return False
        self._raw_call("completed", self.no_prior_state, ctypes.byref(self._enter), ctypes.byref(self._terminate))
        if self._terminate.value:
            self._terminated(self.time, f"terminateSimulation from {self.RAW['completed'][0]}")
        return bool(self._enter.value)

    # --- initialization
    def exit_initialization(self) -> None:
        """Leave initialization mode, then the event iteration, continuous-time mode, the states and indicators
        read from the FMU, and the solver set up (model exchange's initialization in FMI 2.0 and 3.0)."""
        self._fmi("exit_initialization")
        self.initialized = True
        self.event_mode = True
        try:
            self._iterate(self.time)
        except TerminateRequest:  # no row yet to end the run with: as fmpy, an error
            raise SimulationError(f"{self.name}: the model asked to terminate the simulation in its initial event "
                                  f"iteration ({self.CALLS['update'][0]}) at t = {self.time!r} s") from None
        self._continuous_time_mode()
        self.integrator = make_integrator(self, self.options, self.rtol_default)

    def _continuous_time_mode(self) -> None:
        self._fmi("enter_continuous")
        self.event_mode, self.restart_solver = False, True
        if self.nx:
            self._raw_call("get_x", self._pxs, self.nx)
            self.x[:] = self._xs[: self.nx]
        self.z = self._read_indicators(self.time)

    def _iterate(self, t: float) -> None:
        """Discrete-state updates until converged, at most MAX_EVENT_ITERATIONS passes; nextEventTime kept."""
        update = self.CALLS["update"][0]
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, _, _, defined, next_time = self._fmi("update")
            if terminate:
                self._terminated(t, f"terminateSimulation from {update}")
            if not needed:
                self.next_event = float(next_time) if defined else math.inf
                return
        self.broken = True
        raise SimulationError(f"{self.name}: event iteration did not converge in {MAX_EVENT_ITERATIONS} "
                              f"{update} passes at t = {t!r} s")

    def _terminated(self, t: float, why: str) -> None:
        self.terminated = True
        raise TerminateRequest(self.name, self._step_start, t, why)

    def _event(self, t: float) -> None:
        """Handle an event at t [s]: event mode, the event iteration, back to continuous-time mode."""
        self.events += 1
        self._fmi("enter_event")
        self.event_mode = True
        self._iterate(t)
        self._continuous_time_mode()

    # --- stepping
    _step_start = 0.0

    def do_step(self, t: float, h: float) -> None:
        """Integrate from t to t + h [s] with the held inputs, handling time, state and step events on the way;
        `time` is the time reached (errors name it) and t + h after the step."""
        self.watch.instance = self
        t, h = float(t), float(h)
        self._step_start = self.time = t
        t_end, snap = t + h, TIME_EVENT_SNAP * h
        self._raw_call("set_time", t)
        if self.inputs_changed:  # the inputs just set may start an event here (an FMU announces a time event that an
            self.inputs_changed = False  # input's change schedules, e.g. a delay line's entry, in event mode only)
            if self.completed_step():
                self._event(t)
        solver = self.integrator
        while True:
            if self.next_event <= self.time + snap:  # due (at t_end: before the outputs are read there)
                due = self.next_event
                self._event(self.time)
                if self.next_event <= due:  # the FMU names the same time again: it would never advance
                    self.broken = True
                    raise SimulationError(f"{self.name}: nextEventTime = {self.next_event!r} s is not after the "
                                          f"time event handled at t = {self.time!r} s")
                continue
            if self.time >= t_end:
                break
            target = self.next_event if self.next_event < t_end - snap else t_end
            try:
                reached, event = solver.advance(self.time, target)
            except SolverFailure as error:
                self.broken = True
                raise SimulationError(f"{self.name}: the {solver.name} solver could not take a step from t = "
                                      f"{self.time!r} s toward {target!r} s: {error}") from None
            self.time = reached
            if event:
                self._event(reached)
        self.time = t_end

    # --- state
    def get_state(self):
        """The FMU's state with what the adapter keeps (time, nextEventTime, states, indicators); the solver
        restarts here, as it will after a restore of this state."""
        self.restart_solver = True
        return self._fmi("get_state"), self.time, self.next_event, self.x.copy(), self.z.copy()

    def set_state(self, state) -> None:
        """Restore it: the solver restarts from the restored states (CVode is re-initialised at every span's start,
        so the continuation is exactly as the first time)."""
        fmu_state, self.time, self.next_event, x, z = state
        self._fmi("set_state", fmu_state)
        self.x[:], self.z = x, z.copy()
        self.restart_solver = True

    def free_state(self, state) -> None:
        self._fmi("free_state", state[0])

    def free(self) -> None:
        integrator, self.integrator = self.integrator, None
        if integrator is not None and hasattr(integrator, "close"):
            integrator.close()
        super().free()

    def recycle(self) -> bool:
        """Never reused: freed (a prepared run instantiates it again)."""
        self.free()
        return False


class WatchesChanges:
    """Mixed in before a Reals writer of a model-exchange component: tells the solver when a value changed (its
    right-hand side jumps there) and the adapter that inputs were set (a set may schedule an event)."""

    last = None

    def set(self, values=None) -> None:
        super().set(values)
        now = tuple(self.values[: self.n])
        self.slave.inputs_changed = True  # a set at a new time may schedule an event (contract 4: every set)
        if now != self.last:  # the right-hand side jumps: the solver restarts
            self.slave.restart_solver, self.last = True, now


def set_in_event_mode(model: IntegratedModel, send) -> None:
    """Send discrete inputs (send(): the version's set call): model exchange sets them in event mode, so a set in
    continuous-time mode is an event (enter event mode, set, iterate, back)."""
    if not model.initialized or model.event_mode:
        return send()
    model.events += 1
    model._fmi("enter_event")
    model.event_mode = True
    send()
    model._iterate(model.time)
    model._continuous_time_mode()


class SetsInEventMode:
    """Mixed in before a Discretes writer of a model-exchange component (`slave` the component): set_in_event_mode."""

    def set(self) -> None:
        set_in_event_mode(self.slave, super().set)


class EventModeDiscretes(Discretes):
    """A writer of discrete inputs of a model-exchange component around the version's writer `inner` (its `values`
    buffer shared): set_in_event_mode."""

    def __init__(self, model: IntegratedModel, inner: Discretes):
        self.slave, self.inner = model, inner
        self.kind, self.n, self.values = inner.kind, inner.n, inner.values
        self.value_references = inner.value_references

    def get(self):
        return self.inner.get()

    def set(self) -> None:
        set_in_event_mode(self.slave, self.inner.set)


def state_names(md, nx: int) -> list[str]:
    """The state variables' names in the order of the continuous-state vector (the derivatives of ModelStructure:
    each one's `derivative` attribute), 'x[i]' where the description does not say."""
    names = [f"x[{i}]" for i in range(nx)]
    for i, unknown in enumerate(getattr(md, "derivatives", [])[:nx]):
        state = getattr(getattr(unknown, "variable", None), "derivative", None)
        if state is not None:
            names[i] = state.name
    return names


__all__ = ["EventModeDiscretes", "IntegratedModel", "MAX_EVENT_ITERATIONS", "SetsInEventMode", "TIME_EVENT_SNAP",
           "WatchesChanges", "set_in_event_mode", "state_names"]
