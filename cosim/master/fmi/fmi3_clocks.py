"""FMI 3.0 co-simulation FMUs run with Event Mode (a clocked partition such as PHDController_clocked.fmu, a
supervisor with an output clock, or any FMU with hasEventMode whose component asks for Event Mode): the adapter of
fmi3_cs with Event Mode.

- Instantiated with eventModeUsed = true (the FMU must declare hasEventMode) and earlyReturnAllowed = true only for
  an FMU with output clocks that declares mightReturnEarlyFromDoStep, when the run can split steps (`early_return`,
  cosim.master.event_points: every FMU takes variable steps, single rate).
- Periodic input clocks (intervalVariability constant: intervalDecimal / shiftDecimal of the model description;
  fixed, tunable: fmi3GetIntervalDecimal / fmi3GetShiftDecimal in Initialization Mode, read once): tick k at
  start + shift + k * interval, in the decimals they are written as (no float countdown). Triggered input clocks:
  activated by a connection from another FMU's output clock (Coupling.clock_links), at the instant it fired.
- events_at(t) (called by cosim.master.event_points before the step from t, in the order of the clock connections,
  sources first; else by do_step): when a clock ticks, a triggered clock was activated or an announced time event
  (nextEventTime) is due: fmi3EnterEventMode, fmi3SetClock, the clocked inputs of the active clocks (held by the
  adapter in between: FMI 3.0 allows setting them only while their clock is active), fmi3UpdateDiscreteStates until
  it converges (at most MAX_UPDATES calls, else a named error), the output clocks read (fmi3GetClock; a tick is a
  results event and activates the connected triggered clocks), fmi3EnterStepMode.
- do_step: fmi3DoStep; eventHandlingNeeded: Event Mode at the step's end (the same update and output clocks); an
  early return the master did not foresee (probe) is a named error; a time event announced at t inside the step
  from t is stepped to and handled there (the inputs held). terminateSimulation ends the run as in fmi3_cs.
- probe(t, t_end): where a step would return early (the FMU's state saved and restored): the master makes that
  instant a communication point, so no FMU steps past it.
- Refused by name (files.unsupported_kind): countdown and changing input clocks, output clocks other than triggered.
- Saved states hold the FMU's state, the clocks' next ticks, pending activations and the ticks recorded. The compiled
  loop does not run these components (native_calls() is None): a system with one runs the Python loop.
"""
from __future__ import annotations

import math
from fractions import Fraction

from fmpy.fmi3 import fmi3Float64, fmi3IntervalQualifier, fmi3ValueReference

from cosim.errors import ConfigurationError, SimulationError, TerminateRequest
from cosim.master.fmi.fmi3_cs import FmuSlave3
from cosim.master.time_grid import close, exact
from cosim.master.fmu_interface import Discretes, Reals
from cosim.platform.model_description import model_description_xml
from cosim.platform.safe_xml import parse_xml

MAX_UPDATES = 100  # fmi3UpdateDiscreteStates calls at one instant before the run stops with a named error
PERIODIC = ("constant", "fixed", "tunable")  # the input clocks the master activates at their ticks


class PeriodicClock:
    """One periodic input clock: `name`, `vr`, interval and shift [s] once known (exact_interval, exact_shift: the
    decimals they were written as, or intervalCounter / resolution and shiftCounter / resolution), `k` the index of
    its next tick (`written`: its <Clock> element's attributes, or None). Tick k is at start + shift + k * interval computed in
    those decimals and rounded once (no float countdown)."""

    def __init__(self, variable, written):
        self.name, self.vr, self.variability = variable.name, variable.valueReference, variable.intervalVariability
        self.interval = self.shift = None
        self.exact_interval = self.exact_shift = None
        self.k = 0
        self.exact_start = Fraction(0)
        if self.variability == "constant" and written is not None and written.get("intervalDecimal"):
            self.set_period(float(written.get("intervalDecimal")), float(written.get("shiftDecimal") or 0.0))
        elif self.variability == "constant" and written is not None and written.get("intervalCounter"):
            resolution = int(written.get("resolution") or 1)  # the interval as a fraction of seconds
            self.exact_interval = Fraction(int(written.get("intervalCounter")), resolution)
            self.exact_shift = Fraction(int(written.get("shiftCounter") or 0), resolution)
            self.interval, self.shift = float(self.exact_interval), float(self.exact_shift)

    def set_period(self, interval: float, shift: float) -> None:
        """Interval and shift [s] (floats, taken as the decimals they print as)."""
        self.interval, self.shift = interval, shift
        if math.isfinite(interval) and math.isfinite(shift):
            self.exact_interval, self.exact_shift = exact(interval), exact(shift)

    def restart(self, start_time: float) -> None:
        self.exact_start, self.k = exact(start_time), 0

    def tick_time(self, k: int | None = None) -> float:
        """The time of tick k (None: the next one) [s]."""
        k = self.k if k is None else k
        return float(self.exact_start + self.exact_shift + k * self.exact_interval)

    def ticks_at(self, component: str, t: float, h: float) -> bool:
        """Whether the clock ticks at t [s] (the tick is then consumed; h [s]: the step instants are compared on);
        SimulationError when the run passed its next tick without a communication point."""
        tick = self.tick_time()
        if close(tick, t, h):
            self.k += 1
            return True
        if tick < t:  # a tick missed (the step did not start at it)
            raise SimulationError(f"{component}: clock {self.name} ticks at t = {tick!r} s, which the run passed "
                                  f"without a communication point (step from t = {t!r} s)")
        return False

    def check_inside(self, component: str, t: float, end: float, h: float) -> None:
        """SimulationError when its next tick falls inside the step from t to end [s] (the master splits steps at
        ticks, cosim.master.event_points: never, unless the step is driven otherwise)."""
        tick = self.tick_time()
        if t < tick < end and not close(tick, end, h) and not close(tick, t, h):
            raise SimulationError(f"{component}: clock {self.name} ticks at t = {tick!r} s, between the "
                                  f"communication points {t!r} and {end!r} s")

    def next_after(self, t: float, h: float) -> float:
        """Its first tick after t [s] (a tick at t, not yet consumed, is t's)."""
        tick = self.tick_time()
        return self.tick_time(self.k + 1) if close(tick, t, h) or tick < t else tick


_WRITTEN: dict[int, tuple] = {}  # id(model description) -> (it, its clocks' attributes); fmpy's has __slots__


def written_clocks(md, fmu_path) -> dict[str, dict]:
    """{clock name: the attributes of its <Clock> element} of the FMU at fmu_path whose description is `md`. fmpy
    reads no intervalDecimal of a Clock (0.3.32): the XML itself, checked against the limits, read once per
    model description (files.open_fmu keeps one per unchanged file, so a sweep's runs do not read it again)."""
    kept = _WRITTEN.get(id(md))
    if kept is not None and kept[0] is md:
        return kept[1]
    root = parse_xml(model_description_xml(fmu_path), f"{fmu_path}: modelDescription.xml")
    written = {e.get("name"): dict(e.attrib) for e in root.iter("Clock")}
    _WRITTEN[id(md)] = (md, written)  # md kept with it, so its id is not reused (as files._OPENED keeps it)
    return written


def declared_clocks(md, fmu_path) -> list[PeriodicClock]:
    """The input clocks of an FMI 3.0 model description, their intervals and shifts as declared (constant ones:
    intervalDecimal, shiftDecimal or intervalCounter / resolution; the others None until Initialization Mode)."""
    written = written_clocks(md, fmu_path)
    return [PeriodicClock(v, written.get(v.name)) for v in md.modelVariables
            if v.type == "Clock" and v.causality == "input"]


class ClockedSlave3(FmuSlave3):
    """An FMI 3.0 co-simulation FMU run with Event Mode: its periodic input clocks activated at their ticks, its
    triggered input clocks when a connected output clock fires, the time events it announces (nextEventTime) and
    the events its steps ask for (eventHandlingNeeded) handled in Event Mode; its output clocks read there."""

    EVENT_MODE = True

    def __init__(self, name: str, fmu_path, reuse: bool = True, early_return: bool = False):
        self.early_return = early_return
        self.in_event_mode = False
        self.held: list = []  # writers of clocked inputs (HeldWriter): sent when their clock is active
        self.next_event: float | None = None  # the nextEventTime of the last fmi3UpdateDiscreteStates [s]
        self.converged = False  # the discrete states updated since Event Mode was entered
        self.ready_at: float | None = None  # the instant whose events events_at handled, before its step
        self.pending: list[tuple[str, float]] = []  # triggered input clocks activated by a connection: (name, t)
        self.fired: list[dict] = []  # the output clocks' ticks (results events)
        self.targets: dict[str, list] = {}  # output clock -> [(slave, its triggered input clock)]
        super().__init__(name, fmu_path, reuse)
        inputs = declared_clocks(self.md, fmu_path)
        self.clocks = [clock for clock in inputs if clock.variability in PERIODIC]
        self.triggered = {clock.name: clock.vr for clock in inputs if clock.variability == "triggered"}
        self.output_clocks = [(v.name, v.valueReference) for v in self.md.modelVariables
                              if v.type == "Clock" and v.causality == "output"]
        self.clock_of = {v.name: frozenset(c.name for c in v.clocks) for v in self.md.modelVariables
                         if v.causality == "input" and v.clocks}
        self.clocked_inputs = set(self.clock_of)

    def _instantiate_options(self) -> dict:
        if not self.interface.hasEventMode:
            why = ("it has clocks" if any(v.type == "Clock" for v in self.md.modelVariables)
                   else "its component asks for Event Mode")
            raise ConfigurationError(f"component {self.name!r}: {why} but the FMU has no Event Mode (hasEventMode "
                                     "is false)")
        outputs = any(v.type == "Clock" and v.causality == "output" for v in self.md.modelVariables)
        self.early_allowed = bool(self.early_return and outputs and self.interface.mightReturnEarlyFromDoStep)
        return dict(eventModeUsed=True, earlyReturnAllowed=self.early_allowed)

    def native_calls(self):
        return None  # the Python loop runs clocked components

    def direct_dependencies(self, initialization: bool) -> dict[str, set[str]]:
        """As declared, except that a clocked output does not depend directly on clocked inputs: the adapter
        computes it at a tick before the step, from the inputs set for it, so from the loops' view it
        changes only by stepping (as an FMI 2.0 sampled-data controller's output does)."""
        declared = super().direct_dependencies(initialization)
        clocked_outputs = {v.name for v in self.md.modelVariables if v.causality == "output" and v.clocks}
        return {name: (inputs - self.clocked_inputs if name in clocked_outputs else inputs)
                for name, inputs in declared.items()}

    def enter_initialization(self, start_time: float) -> None:
        super().enter_initialization(start_time)
        self.next_event, self.ready_at, self.pending, self.fired = None, None, [], []
        for clock in self.clocks:
            clock.restart(start_time)

    def exit_initialization(self) -> None:
        """Read the fixed and tunable clocks' intervals and shifts (Initialization Mode, after the start values),
        then fmi3ExitInitializationMode: the FMU is in Event Mode. Without periodic clocks its discrete states are
        updated there (its first time event and output clocks known before the first step)."""
        for clock in self.clocks:
            if clock.variability != "constant" or clock.interval is None:
                vr = (fmi3ValueReference * 1)(clock.vr)
                interval, qualifier, shift = (fmi3Float64 * 1)(), (fmi3IntervalQualifier * 1)(), (fmi3Float64 * 1)()
                self._call(f"fmi3GetIntervalDecimal({clock.name})", self.fmu.getIntervalDecimal, vr, interval,
                           qualifier)
                self._call(f"fmi3GetShiftDecimal({clock.name})", self.fmu.getShiftDecimal, vr, shift)
                clock.set_period(float(interval[0]), float(shift[0]))
            if not (clock.interval and clock.interval > 0 and math.isfinite(clock.interval)
                    and math.isfinite(clock.shift) and clock.shift >= 0):
                raise ConfigurationError(f"component {self.name!r}: clock {clock.name} has interval "
                                         f"{clock.interval!r} s and shift {clock.shift!r} s; a periodic clock needs "
                                         "an interval > 0 and a shift >= 0")
        super().exit_initialization()
        self.in_event_mode, self.converged = True, False
        if not self.clocks:
            self._event_update(self.time)

    # clocked inputs: held between activations of their clocks
    def reals_in(self, names) -> Reals:
        return self._held(super().reals_in, names)

    def discretes_in(self, names) -> Discretes:
        return self._held(super().discretes_in, names)

    def _held(self, make, names):
        """make(names) for unclocked inputs; a HeldWriter per set of clocks for clocked ones; for a mix, a
        SplitWriter of them all (the unclocked ones sent at once)."""
        names = list(names)
        groups: dict = {}
        for position, name in enumerate(names):
            groups.setdefault(self.clock_of.get(name), []).append(position)
        if not groups or list(groups) == [None]:
            return make(names)
        parts = []
        for clocks, positions in groups.items():
            writer = make([names[k] for k in positions])
            if clocks is not None:
                writer = HeldWriter(self, writer, clocks)
                self.held.append(writer)
            parts.append((positions, writer))
        return parts[0][1] if len(parts) == 1 else SplitWriter(names, parts)

    # events
    def next_event_after(self, t: float, h: float) -> float | None:
        """Its first event after t [s] (a clock's tick or the announced nextEventTime; one at t is t's), or None;
        h [s] the step it is compared on (cosim.master.event_points)."""
        times = [clock.next_after(t, h) for clock in self.clocks]
        if self.next_event is not None and self.next_event > t and not close(self.next_event, t, h):
            times.append(self.next_event)
        return min(times) if times else None

    def events_at(self, t: float, h: float) -> None:
        """The events of the instant t [s] before the step from it (h [s]: the step, for comparing instants):
        Event Mode when a clock ticks, a triggered clock was activated or a time event is due; Step Mode after."""
        if self.ready_at is not None and self.ready_at == t:
            return
        self.time = t
        self.watch.instance = self
        ticking = [clock for clock in self.clocks if clock.ticks_at(self.name, t, h)]
        activated, later = [], []  # (a clock fired at the end of a step this component takes next: later)
        for name, at in self.pending:
            if close(at, t, h):
                activated.append(name)
            elif at < t:
                raise SimulationError(f"{self.name}: its triggered clock {name} was activated at t = {at!r} s, "
                                      f"after it had stepped from that instant (now t = {t!r} s)")
            else:
                later.append((name, at))
        self.pending = later
        due = self.next_event is not None and (close(self.next_event, t, h) or self.next_event < t)
        if ticking or activated or due:
            if not self.in_event_mode:
                self._call("fmi3EnterEventMode", self.fmu.enterEventMode)
                self.in_event_mode = True
            active = {clock.name for clock in ticking} | set(activated)
            for clock in ticking:
                self._call(f"fmi3SetClock({clock.name})", self.fmu.setClock, [clock.vr], [True])
            for name in dict.fromkeys(activated):
                self._call(f"fmi3SetClock({name})", self.fmu.setClock, [self.triggered[name]], [True])
            for writer in self.held:
                if writer.clocks & active:
                    writer.send()
            self.converged = False
        if self.in_event_mode:
            if not self.converged:
                self._event_update(t)
            self._call("fmi3EnterStepMode", self.fmu.enterStepMode)
            self.in_event_mode = False
        self.ready_at = t

    def probe(self, t: float, t_end: float) -> float | None:
        """Where its step from t to t_end [s] returns early (an event inside it, e.g. an output clock's), its state
        restored after; None when it does not, cannot return early, or cannot be probed (in Event Mode, or no
        state to save)."""
        if not self.early_allowed or self.in_event_mode or not self.can_save_state:
            return None
        state = FmuSlave3.get_state(self)
        try:
            status = self._raw_do_step(t, t_end - t, 0)
            outcome = self.outcome
            if status >= 3:
                self._step_failed(t, status)
            early = float(outcome.last) if status <= 1 and outcome.early and not outcome.terminate else None
        finally:
            if not self.broken:
                FmuSlave3.set_state(self, state)
                FmuSlave3.free_state(self, state)
        return early if early is not None and t < early < t_end else None

    # stepping
    def do_step(self, t: float, h: float) -> None:
        """The events at t (events_at, when the loop has not handled them), fmi3DoStep to t + h [s] (a time event
        announced at t inside the step: stepped to, handled, stepped on; the inputs held), Event Mode at its end
        when asked for."""
        if self.ready_at is None or self.ready_at != t:
            self.events_at(t, h)
        self.ready_at = None
        self.time = t
        self.watch.instance = self
        end = t + h
        for clock in self.clocks:
            clock.check_inside(self.name, t, end, h)
        while self.next_event is not None and t < self.next_event < end and not close(self.next_event, end, h) \
                and not close(self.next_event, t, h):  # announced at t: inside this step
            if not self.can_vary_step:
                raise SimulationError(f"{self.name}: its time event at t = {self.next_event!r} s, announced at "
                                      f"t = {t!r} s, falls inside its step to {end!r} s, and it cannot take "
                                      "variable steps (canHandleVariableCommunicationStepSize is false)")
            t = self._step(t, self.next_event - t)
            if self.outcome.event:  # the FMU asked for it at the step's end: handled there
                continue
            self.time = t
            self._call("fmi3EnterEventMode", self.fmu.enterEventMode)
            self._event_update(t)
            self._call("fmi3EnterStepMode", self.fmu.enterStepMode)
        self._step(t, end - t)
        self.time = end

    def _step(self, t: float, h: float) -> float:
        """fmi3DoStep from t by h [s]; eventHandlingNeeded handled at the step's end (Event Mode, discrete states
        updated, output clocks read, Step Mode). Returns the time reached [s]."""
        status = self._raw_do_step(t, h, self.no_prior_state)
        outcome = self.outcome
        if outcome.early and status <= 1 and not outcome.terminate:
            if not close(float(outcome.last), t + h, h):
                self.broken = True
                raise SimulationError(f"{self.name}: fmi3DoStep returned early at t = {float(outcome.last)!r} s, "
                                      f"inside the step from t = {t!r} to {t + h!r} s, though the master's probe of "
                                      "that step had not (its inputs changed in between)")
        elif status > 1 or outcome.terminate or outcome.early:
            self._step_failed(t, status)
        if outcome.event:  # an event inside the FMU at the step's end: handled there
            self.time = t + h
            self._call("fmi3EnterEventMode", self.fmu.enterEventMode)
            self._event_update(t + h)
            self._call("fmi3EnterStepMode", self.fmu.enterStepMode)
        return t + h

    def _event_update(self, t: float) -> None:
        """In Event Mode at t [s]: fmi3UpdateDiscreteStates until converged, then the output clocks read: each that
        ticked is recorded and activates the triggered clocks connected to it."""
        self._update_discrete_states(t)
        for name, vr in self.output_clocks:
            if self._call(f"fmi3GetClock({name})", self.fmu.getClock, [vr])[0]:
                self.fired.append({"event": "clock", "component": self.name, "clock": name, "time": t})
                for target, clock in self.targets.get(name, ()):
                    target.pending.append((clock, t))

    def _update_discrete_states(self, t: float) -> None:
        for _ in range(MAX_UPDATES):
            need, terminate, _, _, defined, next_time = self._call("fmi3UpdateDiscreteStates",
                                                                    self.fmu.updateDiscreteStates)
            self.next_event = float(next_time) if defined else None
            self.converged = not need
            if terminate:
                self.terminated = True
                raise TerminateRequest(self.name, t, t, "", flag="terminateSimulation in fmi3UpdateDiscreteStates")
            if not need:
                return
        raise SimulationError(f"{self.name}: fmi3UpdateDiscreteStates did not converge in {MAX_UPDATES} calls at "
                              f"t = {t!r} s")

    # state: the FMU's and the clocks' next ticks
    def get_state(self):
        return (super().get_state(), [clock.k for clock in self.clocks], self.in_event_mode, self.next_event,
                self.converged, self.ready_at, list(self.pending), len(self.fired))

    def set_state(self, state) -> None:
        fmu_state, ticks, self.in_event_mode, self.next_event, self.converged, self.ready_at, pending, fired = state
        super().set_state(fmu_state)
        for clock, k in zip(self.clocks, ticks):
            clock.k = k
        self.pending = list(pending)
        del self.fired[fired:]

    def free_state(self, state) -> None:
        super().free_state(state[0])


class HeldWriter:
    """A writer of inputs clocked by `clocks` (names): values go to the FMU in Initialization Mode and when one of
    those clocks is active (ClockedSlave3.events_at), and are held in between; otherwise the writer it wraps
    (`values`, `n`, `kind`, `value_references` are its)."""

    def __init__(self, slave: ClockedSlave3, writer, clocks: frozenset):
        self.slave, self.writer, self.clocks = slave, writer, clocks
        self.values, self.n = writer.values, writer.n
        self.names = getattr(writer, "names", None)
        self.kind = getattr(writer, "kind", None)
        self.value_references = writer.value_references

    def set(self, values=None) -> None:
        if values is not None:
            self.values[: self.n] = values
        if not self.slave.initialized:  # Initialization Mode: clocked inputs may be set
            self.send()

    def send(self) -> None:
        self.writer.set()

    def get(self):
        return self.writer.get()


class SplitWriter:
    """A writer of inputs of several clocks (and unclocked ones) together: `values` in the order of `names`; set()
    hands each part its values (`parts`: (positions, writer)): unclocked ones sent now, clocked ones held."""

    def __init__(self, names, parts):
        self.names, self.n, self.parts = list(names), len(names), parts
        self.kind = getattr(parts[0][1], "kind", None)
        self.values = [0] * max(1, self.n)
        self.value_references = [0] * self.n
        for positions, writer in parts:
            for k, vr in zip(positions, writer.value_references):
                self.value_references[k] = vr

    def set(self, values=None) -> None:
        if values is not None:
            self.values[: self.n] = values
        for positions, writer in self.parts:
            for j, k in enumerate(positions):
                writer.values[j] = self.values[k]
            writer.set()
