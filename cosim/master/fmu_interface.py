"""What the master's loops need from one component, whatever the FMI version or interface behind it.

The loops (coupling, algorithms, rollback, manipulators, observers, execution, the dry run and the compiled loop)
use only this interface; adapters implement it (cosim.master.fmi: FMI 2.0 co-simulation) and
cosim.master.fmi.instantiate picks the adapter from the model description. Further adapters (FMI 3.0, model
exchange with an integrator) plug in there without touching the loops.

Call order of one run, as the state machine of FMI co-simulation prescribes:

    instance = instantiate(name, fmu_path, reuse)       # instantiated: every variable at its start value
    instance.enter_initialization(t0)                    # then set_start_values(...) and Real/discrete sets/gets
    instance.exit_initialization()
    instance.do_step(t, h) ...                           # t [s] from the master's grid, h > 0 [s]
    instance.get_state() / set_state(s) / free_state(s)  # only when can_save_state
    instance.free()                                      # always, whatever happened; safe to call twice

Times are in seconds. Values are SI in the units of the model description (the master converts nothing;
connections check that units match). Failures are raised, never returned: DiscardError (the component could not
complete the call, e.g. a step it may manage in smaller pieces), TerminateRequest (it asks to end the run: its
model's normal end), SimulationError (anything worse; the message names the component, the call, the status and
the time), ConfigurationError (the system does not fit the component: unknown variable, wrong causality).
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections import deque
from typing import NamedTuple

from cosim.errors import ConfigurationError, SimulationError


class NativeCalls(NamedTuple):
    """Addresses (ints) of C functions a compiled loop may call directly, with `component` their first argument.

    get_real / set_real: int32 f(void *component, const uint32 *value_references, size_t n, double *values);
    do_step: int32 f(void *component, double t, double h, int32 no_state_restore_before_t), t and h [s];
    get_integer / get_boolean: int32 f(void *component, const uint32 *value_references, size_t n, int32 *values)
    (Integer and Enumeration; Boolean as 0 or not 0), 0 when the component has none (its recorded Integers and
    Booleans then need the Python loop).
    A returned status > 1 is a failure; FmuInstance.native_failed turns it into the error the Python path
    raises. An adapter whose component has no such functions offers none (native_calls() is None).

    abi = 3 (FMI 3.0): get_real / set_real / get_integer take a fifth argument, the number of values (= n);
    do_step is int32 f(void *instance, double t, double h, bool no_set_state_prior, bool *event_handling_needed,
    bool *terminate, bool *early_return, double *last_successful_time), its four outputs written to step_out +
    0, 1, 2 and 8 (a buffer of the adapter's); a step that sets a flag is handed to native_failed with its
    status (which may be OK), and the adapter reads the flags there. get_boolean is 0 (FMI 3.0 Booleans are bytes)."""

    component: int
    get_real: int
    set_real: int
    do_step: int
    get_integer: int = 0
    get_boolean: int = 0
    abi: int = 2
    step_out: int = 0


class NativeStartCalls(NamedTuple):
    """Addresses (ints) of the C functions that start a run of a co-simulation component, with NativeCalls'
    `component` as first argument, for a start in compiled code (cosim.master.compiled_start), offered by an
    adapter that vouches its FMU changes nothing of the host (no chdir, no signal handler):

    setup: int32 f(c, int32 tolerance_defined, double tolerance, double start_time, int32 stop_time_defined, double
    stop_time), the experiment's set-up; enter / exit: int32 f(c), entering and leaving initialization mode;
    set_integer / set_boolean: as NativeCalls.get_integer, setting. A status > 1 is a failure (the caller then
    starts the run again through the adapter's own calls, which name it)."""

    setup: int
    enter: int
    exit: int
    set_integer: int
    set_boolean: int


class Reals(ABC):
    """Batched access to a fixed list of Real variables of one component (made once, used every step).

    `names` the variables, `n` their count, `value_references` their references (for NativeCalls), `values` a
    buffer of at least n floats (indexable and sliceable) that get() fills and set() sends."""

    names: list[str]
    n: int
    value_references: list[int]
    values: object

    @abstractmethod
    def get(self):
        """Read the n values into `values` and return it (only its first n entries are the values)."""

    @abstractmethod
    def set(self, values=None) -> None:
        """Send `values` (a sequence of n floats) or, when None, the first n entries of `values` as they are."""


class Discretes(ABC):
    """Batched access to a fixed list of Integer/Enumeration or Boolean variables (values as Python ints; Boolean
    0 or 1); `values` a buffer of at least n ints, `kind` 'Integer' (Integer and Enumeration) or 'Boolean',
    `value_references` the variables' references (for NativeCalls)."""

    n: int
    values: object
    kind: str
    value_references: list[int]

    @abstractmethod
    def get(self) -> list[int]:
        """Read the n values into `values` and return them as a list."""

    @abstractmethod
    def set(self) -> None:
        """Send the first n entries of `values`."""


class StepWatch:
    """Which component is in (or was last in) do_step during one run, for the message of the run's timeout.

    A run makes one and hands it to each of its instances (`FmuInstance.watch`); do_step sets `instance`. A
    compiled loop may put a stand-in there that has the same `time` and describe_stepping (and is false while
    no component has stepped)."""

    __slots__ = ("instance",)

    def __init__(self):
        self.instance = None

    def describe(self) -> str:
        """'component 'x' was stepping (... at t = 0.1 s)' or 'no component was stepping'."""
        instance = self.instance
        return instance.describe_stepping(instance.time) if instance else "no component was stepping"


class FmuInstance(ABC):
    """One instantiated component. Attributes every adapter keeps:

    name: the instance name (the component's name in the system);
    time: [s] the component's current time: t while do_step(t, h) runs (errors name it), t + h after it;
    log: the component's recent messages, (level, text) pairs, level 0 info, 1 warning, 2 and up errors;
    variables: name -> variable, in the model description's order; a variable has name, causality ('input',
        'output', 'parameter', ...), type ('Real', 'Integer', 'Enumeration', 'Boolean', 'String') and unit
        (or None);
    broken: a call failed so that only free() may follow (no state may be freed or restored);
    watch: the StepWatch do_step reports to;
    no_prior_state: 1 when no set_state to a time before the current step can follow (the default), 0 while a
        rollback may follow (cosim.master.rollback): the component must then keep what a restore needs;
    ending: the FMU call free() is in, as the adapter names it (FMI 2.0: terminate, free instance or reset; ""
        before), named by cosim.master.instance_end when it does not return."""

    name: str
    time: float
    log: deque
    variables: dict
    broken: bool
    watch: StepWatch
    no_prior_state: int
    ending: str = ""

    def variable(self, name: str, causality: str | None = None):
        """The variable `name`, checked to exist (and to have `causality`); ConfigurationError otherwise."""
        if name not in self.variables:
            raise ConfigurationError(f"component {self.name!r} has no variable {name!r}")
        v = self.variables[name]
        if causality and v.causality != causality:
            raise ConfigurationError(f"{self.name}.{name} has causality {v.causality}, not {causality}")
        return v

    @abstractmethod
    def direct_dependencies(self, initialization: bool) -> dict[str, set[str]]:
        """Output name -> the inputs it depends on directly at communication points (or, initialization=True, in
        initialization mode); an output that declares nothing depends on every input."""

    # capabilities
    @property
    @abstractmethod
    def can_save_state(self) -> bool:
        """Whether get_state / set_state / free_state work (discarded steps can be retried)."""

    @property
    def can_vary_step(self) -> bool:
        """Whether the component accepts a communication step other than the run's (discard retries take
        substeps); FMI: canHandleVariableCommunicationStepSize. Components that are not FMUs: True."""
        return True

    @property
    def can_reset(self) -> bool:
        """Whether free() resets a healthy instance and keeps it for a later run of the same file and name instead
        of freeing it (repeated runs then instantiate nothing)."""
        return False

    def native_calls(self) -> NativeCalls | None:
        """The C functions a compiled loop may call for this component, or None (it then runs the Python loop)."""
        return None

    def native_start_calls(self) -> NativeStartCalls | None:
        """The C functions that set up and initialize a run of this component, for a compiled start
        (cosim.master.compiled_start), or None: its runs start through the Python calls above."""
        return None

    # initialization
    @abstractmethod
    def set_start_values(self, values: dict) -> None:
        """Set variables by name before or during initialization: Real, Integer/Enumeration, Boolean, String."""

    @abstractmethod
    def enter_initialization(self, start_time: float) -> None:
        """Set up the experiment from start_time [s] and enter initialization mode (time becomes start_time)."""

    @abstractmethod
    def exit_initialization(self) -> None:
        """Leave initialization mode: the component checks its parameters here and is ready to step."""

    # values
    @abstractmethod
    def reals_out(self, names) -> Reals:
        """Reader of the Real variables `names` (any causality)."""

    @abstractmethod
    def reals_in(self, names) -> Reals:
        """Writer of the Real inputs `names` (checked to be inputs)."""

    @abstractmethod
    def discretes_out(self, names) -> Discretes:
        """Reader of Integer/Enumeration or Boolean variables `names` (all of one kind)."""

    @abstractmethod
    def discretes_in(self, names) -> Discretes:
        """Writer of Integer/Enumeration or Boolean inputs `names` (all of one kind)."""

    # stepping
    @abstractmethod
    def do_step(self, t: float, h: float) -> None:
        """Advance from t by h [s], h > 0, with the inputs as last set; sets watch.instance to self. The outcome
        other than success is raised: DiscardError (retry it smaller, after set_state), TerminateRequest (the
        component's event that ends the run: its rows so far are the result) or SimulationError."""

    def describe_stepping(self, t: float) -> str:
        """How a run's timeout names this component stepping from t [s]."""
        return f"component {self.name!r} was stepping (do_step at t = {t!r} s)"

    def native_failed(self, call: str, status: int) -> None:
        """Raise what the Python path raises when the NativeCalls function `call` ('get_real', 'set_real',
        'do_step', 'get_integer' or 'get_boolean') returned `status` (> 1; FMI 3.0 do_step: any, with a flag set)."""
        raise SimulationError(f"{self.name}: {call} returned status {status} at t = {self.time!r} s")

    # state
    @abstractmethod
    def get_state(self):
        """A saved copy of the component's whole state (free it with free_state)."""

    @abstractmethod
    def set_state(self, state) -> None:
        """Restore a state saved by get_state (time included)."""

    @abstractmethod
    def free_state(self, state) -> None:
        """Release a state saved by get_state."""

    # end
    @abstractmethod
    def free(self) -> None:
        """End the instance (terminate when its state allows, then free or hand it back for reuse); safe to call
        twice, and after any failure."""
