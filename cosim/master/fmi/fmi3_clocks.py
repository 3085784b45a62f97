"""FMI 3.0 co-simulation FMUs with periodic input clocks (a clocked partition, e.g. PHDController_clocked.fmu):
the adapter of fmi3_cs with Event Mode, each clock activated at its ticks on the master's grid.

- Instantiated with eventModeUsed = true (the FMU must declare hasEventMode).
- Each input clock is periodic: intervalVariability constant (interval and shift from the model description's
  intervalDecimal / shiftDecimal) or fixed / tunable (fmi3GetIntervalDecimal / fmi3GetShiftDecimal in
  Initialization Mode, after the start values; a tunable interval is read once). Its ticks are at t0 + shift +
  k * interval [s].
- A tick falls on a communication point: do_step(t, h) at a tick t enters Event Mode (the first time: the Event
  Mode fmi3ExitInitializationMode leaves), sets the clocks that tick (fmi3SetClock), sends the clocked inputs the
  loop set since the last tick (clocked inputs are held by the adapter between ticks: FMI 3.0 allows setting them
  only while their clock is active), calls fmi3UpdateDiscreteStates until it converges (at most MAX_UPDATES
  times, else a named error), and enters Step Mode before fmi3DoStep. An interval or shift that is not a whole
  number of the step is a named error at the first step, before any tick (a tick inside (t, t + h) later, e.g.
  after a retry's substeps, too).
- fmi3DoStep's eventHandlingNeeded is honoured: Event Mode at the step's end, the discrete states updated, Step Mode
  again. terminateSimulation (here or in fmi3UpdateDiscreteStates) ends the run as in fmi3_cs. nextEventTime is
  not used for scheduling (the periodic ticks are known); earlyReturn stays not allowed.
- A writer of clocked and unclocked inputs together sends the unclocked ones at once and holds the clocked ones.
- Refused by name (files.unsupported_kind): triggered, countdown or changing input clocks and output clocks.
- Saved states hold the FMU's state and the clocks' next ticks. The compiled loop does not run these components
  (native_calls() is None): a system with one runs the Python loop.
"""
from __future__ import annotations

import math
from fractions import Fraction

from fmpy.fmi3 import fmi3Float64, fmi3IntervalQualifier, fmi3ValueReference

from cosim.errors import ConfigurationError, SimulationError, TerminateRequest
from cosim.master.event_points import close
from cosim.master.fmi.fmi3_cs import FmuSlave3
from cosim.master.time_grid import exact
from cosim.master.fmu_interface import Discretes, Reals
from cosim.platform.model_description import model_description_xml
from cosim.platform.safe_xml import parse_xml

MAX_UPDATES = 100  # fmi3UpdateDiscreteStates calls at one instant before the run stops with a named error


class PeriodicClock:
    """One periodic input clock: `name`, `vr`, interval and shift [s] once known (exact_interval, exact_shift: the
    decimals they were written as), `k` the index of its next tick (`written`: its <Clock> element, or None). Tick k
    is at start + shift + k * interval computed in those decimals and rounded once (no float countdown)."""

    def __init__(self, variable, written):
        self.name, self.vr, self.variability = variable.name, variable.valueReference, variable.intervalVariability
        self.interval = self.shift = None
        self.exact_interval = self.exact_shift = None
        self.k = 0
        self.exact_start = Fraction(0)
        if self.variability == "constant" and written is not None and written.get("intervalDecimal"):
            self.set_period(float(written.get("intervalDecimal")), float(written.get("shiftDecimal") or 0.0))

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
        """Whether the clock ticks at t [s] (the tick is then consumed); SimulationError when its next tick falls
        between t and t + h [s], off the communication points (the master splits steps at ticks: never, unless
        a step was taken past it)."""
        tick = self.tick_time()
        if close(tick, t, h):
            self.k += 1
            return True
        if tick < t:  # a tick missed (the step did not start at it)
            raise SimulationError(f"{component}: clock {self.name} ticks at t = {tick!r} s, which the run passed "
                                  f"without a communication point (step from t = {t!r} s)")
        if tick < t + h and not close(tick, t + h, h):
            raise SimulationError(f"{component}: clock {self.name} ticks at t = {tick!r} s, between the "
                                  f"communication points {t!r} and {t + h!r} s")
        return False

    def next_after(self, t: float, h: float) -> float:
        """Its first tick after t [s] (a tick at t, not yet consumed, is t's)."""
        tick = self.tick_time()
        return self.tick_time(self.k + 1) if close(tick, t, h) or tick < t else tick


def declared_clocks(md, fmu_path) -> list[PeriodicClock]:
    """The input clocks of an FMI 3.0 model description, their intervals and shifts as declared (constant ones:
    intervalDecimal, shiftDecimal; the others None until Initialization Mode). fmpy reads no intervalDecimal of a
    Clock (0.3.32): the XML itself, checked against the limits."""
    root = parse_xml(model_description_xml(fmu_path), f"{fmu_path}: modelDescription.xml")
    written = {e.get("name"): e for e in root.iter("Clock")}
    return [PeriodicClock(v, written.get(v.name)) for v in md.modelVariables
            if v.type == "Clock" and v.causality == "input"]


class ClockedSlave3(FmuSlave3):
    """An FMI 3.0 co-simulation FMU run with Event Mode: its periodic input clocks activated at their ticks, the
    time events it announces (nextEventTime) and the events its steps ask for (eventHandlingNeeded) handled in
    Event Mode. Also an FMU without clocks that declares hasEventMode, when its component asks for Event Mode."""

    EVENT_MODE = True

    def __init__(self, name: str, fmu_path, reuse: bool = True):
        self.in_event_mode = False
        self.held: list = []  # writers of clocked inputs: sent at ticks
        self.next_event: float | None = None  # the nextEventTime of the last fmi3UpdateDiscreteStates [s]
        self.converged = False  # the discrete states updated since Event Mode was entered
        super().__init__(name, fmu_path, reuse)
        self.clocks = declared_clocks(self.md, fmu_path)
        self.clocked_inputs = {v.name for v in self.md.modelVariables if v.causality == "input" and v.clocks}

    def _instantiate_options(self) -> dict:
        if not self.interface.hasEventMode:
            why = ("it has clocks" if any(v.type == "Clock" for v in self.md.modelVariables)
                   else "its component asks for Event Mode")
            raise ConfigurationError(f"component {self.name!r}: {why} but the FMU has no Event Mode (hasEventMode "
                                     "is false)")
        return dict(eventModeUsed=True, earlyReturnAllowed=False)

    def native_calls(self):
        return None  # the Python loop runs clocked components

    def direct_dependencies(self, initialization: bool) -> dict[str, set[str]]:
        """As declared, except that a clocked output does not depend directly on clocked inputs: the adapter
        computes it at a tick inside do_step, from the inputs set before the step, so from the loops' view it
        changes only by stepping (as an FMI 2.0 sampled-data controller's output does)."""
        declared = super().direct_dependencies(initialization)
        clocked_outputs = {v.name for v in self.md.modelVariables if v.causality == "output" and v.clocks}
        return {name: (inputs - self.clocked_inputs if name in clocked_outputs else inputs)
                for name, inputs in declared.items()}

    def enter_initialization(self, start_time: float) -> None:
        super().enter_initialization(start_time)
        self.next_event = None
        for clock in self.clocks:
            clock.restart(start_time)

    def exit_initialization(self) -> None:
        """Read the fixed and tunable clocks' intervals and shifts (Initialization Mode, after the start values),
        then fmi3ExitInitializationMode: the FMU is in Event Mode."""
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
        if not self.clocks:  # its first time event known before the first step (cosim.master.event_points)
            self._update_discrete_states(self.time)

    # clocked inputs: held between ticks
    def reals_in(self, names) -> Reals:
        return self._held(super().reals_in, names)

    def discretes_in(self, names) -> Discretes:
        return self._held(super().discretes_in, names)

    def _held(self, make, names):
        """make(names) for unclocked inputs; a HeldWriter for clocked ones; for a mix, a SplitWriter of both."""
        names = list(names)
        clocked = [n in self.clocked_inputs for n in names]
        if not any(clocked):
            return make(names)
        if all(clocked):
            held = HeldWriter(self, make(names))
            self.held.append(held)
            return held
        held = HeldWriter(self, make([n for n, c in zip(names, clocked) if c]))
        self.held.append(held)
        return SplitWriter(names, clocked, held, make([n for n, c in zip(names, clocked) if not c]))

    # stepping
    def next_event_after(self, t: float, h: float) -> float | None:
        """Its first event after t [s] (a clock's tick or the announced nextEventTime; one at t is t's), or None;
        h [s] the step it is compared on (cosim.master.event_points)."""
        times = [clock.next_after(t, h) for clock in self.clocks]
        if self.next_event is not None and self.next_event > t and not close(self.next_event, t, h):
            times.append(self.next_event)
        return min(times) if times else None

    def do_step(self, t: float, h: float) -> None:
        """At t [s]: Event Mode when a clock ticks or an announced time event is due (clocks set, held clocked
        inputs sent, discrete states updated), Step Mode, fmi3DoStep to t + h [s] (a time event announced at t
        inside the step: stepped to, handled, stepped on; the inputs held), Event Mode at its end when asked for."""
        self.time = t
        self.watch.instance = self
        end = t + h
        ticking = [clock for clock in self.clocks if clock.ticks_at(self.name, t, h)]
        due = self.next_event is not None and (close(self.next_event, t, h) or self.next_event < t)
        if ticking or due:
            if not self.in_event_mode:
                self._call("fmi3EnterEventMode", self.fmu.enterEventMode)
            for clock in ticking:
                self._call(f"fmi3SetClock({clock.name})", self.fmu.setClock, [clock.vr], [True])
            if ticking:
                for writer in self.held:
                    writer.send()
            self.in_event_mode = True
        if self.in_event_mode:
            if ticking or due or not self.converged:
                self._update_discrete_states(t)
            self._call("fmi3EnterStepMode", self.fmu.enterStepMode)
            self.in_event_mode = False
        while self.next_event is not None and t < self.next_event < end and not close(self.next_event, end, h) \
                and not close(self.next_event, t, h):  # announced just now, at t: inside this step
            if not self.can_vary_step:
                raise SimulationError(f"{self.name}: its time event at t = {self.next_event!r} s, announced at "
                                      f"t = {t!r} s, falls inside its step to {end!r} s, and it cannot take "
                                      "variable steps (canHandleVariableCommunicationStepSize is false)")
            t = self._step(t, self.next_event - t, h)
            if self.outcome.event:  # the FMU asked for it at the step's end: handled there
                continue
            self.time = t
            self._call("fmi3EnterEventMode", self.fmu.enterEventMode)
            self._update_discrete_states(t)
            self._call("fmi3EnterStepMode", self.fmu.enterStepMode)
        self._step(t, end - t, h)
        self.time = end

    def _step(self, t: float, h: float, macro: float) -> float:
        """fmi3DoStep from t by h [s]; eventHandlingNeeded handled at the step's end (Event Mode, discrete states
        updated, Step Mode). Returns the time reached [s]."""
        status = self._raw_do_step(t, h, self.no_prior_state)
        outcome = self.outcome
        if status > 1 or outcome.terminate or outcome.early:
            self._step_failed(t, status)
        if outcome.event:  # an event inside the FMU at the step's end: handled there
            self.time = t + h
            self._call("fmi3EnterEventMode", self.fmu.enterEventMode)
            self._update_discrete_states(t + h)
            self._call("fmi3EnterStepMode", self.fmu.enterStepMode)
        return t + h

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
        return super().get_state(), [clock.k for clock in self.clocks], self.in_event_mode, self.next_event

    def set_state(self, state) -> None:
        fmu_state, ticks, in_event_mode, next_event = state
        super().set_state(fmu_state)
        for clock, k in zip(self.clocks, ticks):
            clock.k = k
        self.in_event_mode, self.next_event = in_event_mode, next_event

    def free_state(self, state) -> None:
        super().free_state(state[0])


class HeldWriter:
    """A writer of clocked inputs: values go to the FMU in Initialization Mode and at ticks (ClockedSlave3.do_step),
    and are held in between; otherwise the writer it wraps (`values`, `n`, `kind`, `value_references` are its)."""

    def __init__(self, slave: ClockedSlave3, writer):
        self.slave, self.writer = slave, writer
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
    """A writer of clocked and unclocked inputs together: `values` in the order of `names`; set() sends the
    unclocked ones now and hands the clocked ones to their HeldWriter (sent at ticks)."""

    def __init__(self, names, clocked, held: HeldWriter, direct):
        self.names, self.n = list(names), len(names)
        self.held, self.direct = held, direct
        self.kind = getattr(direct, "kind", None)
        self._places = [(k, c) for k, c in enumerate(clocked)]
        self.values = [0] * max(1, self.n)
        order = iter(held.value_references), iter(direct.value_references)
        self.value_references = [next(order[0]) if c else next(order[1]) for c in clocked]

    def set(self, values=None) -> None:
        if values is not None:
            self.values[: self.n] = values
        i = j = 0
        for k, clocked in self._places:
            if clocked:
                self.held.values[i] = self.values[k]
                i += 1
            else:
                self.direct.values[j] = self.values[k]
                j += 1
        self.direct.set()
        self.held.set()
