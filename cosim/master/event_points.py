"""Communication points between the grid's: where a component in Event Mode needs one inside a macro step (the
tick of a periodic clock whose interval or shift is not a whole number of the step, a time event it announced by
nextEventTime), the Python loop splits the step there.

The record stays on the grid t_n (cosim.master.time_grid): the macro step from t_n to t_{n+1} is taken as pieces
t_n -> e_1 -> ... -> t_{n+1}, each piece as any macro step (signals, the algorithm's exchange and doStep of every
component), so inputs are exchanged at e_k as at any communication point; the observers see t_{n+1} only. The next
point is min(t_{n+1}, every clock's next tick, every announced nextEventTime), asked again after each piece.

A split needs every component to take steps of another size (canHandleVariableCommunicationStepSize, FMI 2.0 and
3.0; model exchange always can) and a single-rate system (step_multiple 1): otherwise a tick off the grid is a named
error before instantiation (`ticks_checked_before_run`, the intervals the model descriptions declare) or, for
intervals known only in Initialization Mode (fixed, tunable), before the first step (EventPoints); an announced time
event off the grid is a named error when it comes (the rows so far kept).

Output clocks: an FMU whose output clock may fire between grid points, and that may return early (allowed only
where steps split), is probed before each piece (its step taken, its state restored): where it would return
early, the piece ends, so every FMU steps exactly to that instant and none past it. The FMUs with output clocks
handle the events of a piece's first instant before it (clock order: sources first), every other FMU in its own
do_step after them, so a triggered clock is activated at the instant its output clock fired. The ticks are the
result's events (`clock_events`).
"""
from __future__ import annotations

from cosim.errors import ConfigurationError, SimulationError
from cosim.master.fmi import declared_clock_periods
from cosim.master.fmi.files import open_fmu
from cosim.master.time_grid import close, off_grid


def declared_variable_steps(md, interface: str | None) -> bool:
    """Whether the FMU of model description `md`, run through `interface`, takes communication steps of any size
    (canHandleVariableCommunicationStepSize; model exchange: the master integrates it, always)."""
    if md.coSimulation is None or interface == "model-exchange":
        return True
    return bool(md.coSimulation.canHandleVariableCommunicationStepSize)


def split_refused(component: str, clock: str, interval, shift, step: float, blockers: list[str]) -> str:
    """The one line saying a clock's ticks fall between communication points and who keeps the master from
    splitting the step there."""
    return (f"{component}: clock {clock} has interval {float(interval)!r} s and shift {float(shift)!r} s, not whole "
            f"numbers of the step {float(step)!r} s, so it ticks between communication points; the master splits a "
            f"step at such a tick only when every FMU can take variable steps in a single-rate system, and "
            f"{'; '.join(blockers)}")


def blockers_of(names_capable_multiples) -> list[str]:
    """Why no step can be split: '<name> cannot take variable steps (canHandleVariableCommunicationStepSize is
    false)' or '<name> steps every k macro steps (step_multiple k)', for (name, can vary, multiple) triples."""
    why = []
    for name, capable, multiple in names_capable_multiples:
        if not capable:
            why.append(f"{name} cannot take variable steps (canHandleVariableCommunicationStepSize is false)")
        if multiple != 1:
            why.append(f"{name} steps every {multiple} macro steps (step_multiple {multiple})")
    return why


def _described(component):
    """The component's model description, or None when its FMU cannot be opened (its instantiation says why, in
    the components' order) or it is no FMU file (a test's stand-in: its instance answers at run time)."""
    try:
        return open_fmu(component.name, component.fmu)[0]
    except ConfigurationError:
        return None


def splits_allowed(system) -> bool:
    """Whether the master may split `system`'s steps (every FMU takes variable steps, as its model description
    declares, and the system is single-rate): then FMUs with output clocks may return early."""
    described = [(c, _described(c)) for c in system.components]
    return not blockers_of((c.name, md is None or declared_variable_steps(md, c.interface), c.step_multiple)
                           for c, md in described)


def event_options(component, early_return: bool) -> dict:
    """instantiate's Event Mode keywords for `component` (none for a plain one): event_mode as it asks,
    early_return for an FMI 3.0 FMU when the run can split steps (splits_allowed)."""
    md = _described(component)
    options = {"event_mode": True} if component.event_mode else {}
    if early_return and md is not None and str(md.fmiVersion) == "3.0":
        options["early_return"] = True
    return options


def ticks_checked_before_run(system, step: float) -> None:
    """Before any instance exists: every clock whose interval the model description declares (constant periodic
    clocks) must tick on the grid of `step` [s] (its component's step_multiple * step), or every component must take
    variable steps in a single-rate system; ConfigurationError (one line) otherwise."""
    described = [(c, _described(c)) for c in system.components]
    blockers = blockers_of((c.name, md is None or declared_variable_steps(md, c.interface), c.step_multiple)
                           for c, md in described)
    if not blockers:
        return
    for component, md in described:
        for clock in declared_clock_periods(component.name, component.fmu) if md is not None else ():
            if off_grid(clock.exact_interval, clock.exact_shift, step * component.step_multiple):
                raise ConfigurationError(split_refused(component.name, clock.name, clock.interval, clock.shift,
                                                       step * component.step_multiple, blockers))


class EventPoints:
    """The extra communication points of one run: `splitting(take)` wraps the loop's take(n, t, h, t_end) so that
    it takes the macro step in pieces ending at the components' events inside it. Before each piece, the events of
    its first instant are handled for the components with output clocks (events_at: signals and connected inputs
    set for that instant first), in the order of their clock connections; every other component handles its
    events in its own do_step, inside the algorithm's step, so after them (the one whose output clock fires
    before the one whose triggered clock it activates). An FMU that may return early is probed (its state
    restored): where it would return, the piece ends, so no FMU steps past that instant. Built after
    initialization (the clocks' intervals known): a tick off the grid that cannot be split is a ConfigurationError
    here."""

    def __init__(self, coupling, step: float, signals=None):
        slaves, multiples = coupling.slaves, coupling.multiples
        self.coupling, self.signals, self.step = coupling, signals, step
        self.blockers = blockers_of((s.name, s.can_vary_step, k) for s, k in zip(slaves, multiples))
        links = getattr(coupling, "clock_links", [])
        for slave in slaves:
            if hasattr(slave, "targets"):
                slave.targets = {}  # wired for this run only
        for source, output, target, clock in links:
            slaves[source].targets.setdefault(output, []).append((slaves[target], clock))
        self.timed = [s for s in slaves if getattr(s, "EVENT_MODE", False)]
        sources = [i for i, s in enumerate(slaves) if getattr(s, "output_clocks", None)]
        self.order = clock_order(sources, [(source, target) for source, _, target, _ in links])
        self.sources = [slaves[i] for i in self.order]
        self.probing = [s for s in self.sources if getattr(s, "early_allowed", False)]
        if self.blockers:
            for slave, k in zip(slaves, multiples):
                for clock in getattr(slave, "clocks", ()) if slave in self.timed else ():
                    if off_grid(clock.exact_interval, clock.exact_shift, step * k):
                        raise ConfigurationError(split_refused(slave.name, clock.name, clock.interval, clock.shift,
                                                               step * k, self.blockers))

    @classmethod
    def of(cls, coupling, step: float, signals=None) -> "EventPoints | None":
        """The run's EventPoints, or None when no component runs in Event Mode."""
        if not any(getattr(s, "EVENT_MODE", False) for s in coupling.slaves):
            return None
        return cls(coupling, step, signals)

    def events_at(self, t: float) -> None:
        """The events of instant t [s] of the components with output clocks, in clock order, with their inputs for
        t."""
        if not self.sources:
            return
        if self.signals:
            self.signals.apply(t, self.coupling)
        for i, slave in zip(self.order, self.sources):
            self.coupling.pull(i)
            slave.events_at(t, self.step)

    def next_inside(self, t: float, t_end: float) -> float | None:
        """The earliest event after t and before t_end [s] (None: none; one at t_end is t_end's): the clocks'
        ticks, the announced time events and where a probed FMU would return early."""
        earliest, who = None, None
        for slave in self.timed:
            e = slave.next_event_after(t, self.step)
            if e is not None and (earliest is None or e < earliest):
                earliest, who = e, slave
        if earliest is None or earliest > t_end or close(earliest, t_end, self.step):
            earliest, who = None, None
        if earliest is not None and self.blockers:
            raise SimulationError(f"{who.name}: its next event at t = {earliest!r} s falls between the communication "
                                  f"points {t!r} and {t_end!r} s; the master splits a step there only when every FMU "
                                  f"can take variable steps in a single-rate system, and {'; '.join(self.blockers)}")
        for slave in self.probing if not self.blockers else ():
            e = slave.probe(t, earliest if earliest is not None else t_end)
            if e is not None and not close(e, t, self.step):
                earliest = e
        return earliest

    def splitting(self, take):
        """take(n, t, h, t_end), taken in pieces that end at the events inside (t, t_end)."""
        def take_in_pieces(n: int, t: float, h: float, t_end: float) -> None:
            start = t
            while True:
                self.events_at(start)
                point = self.next_inside(start, t_end)
                if point is None:
                    take(n, start, t_end - start if start != t else h, t_end)
                    return
                take(n, start, point - start, point)
                start = point
        return take_in_pieces


def clock_order(components: list[int], links: list[tuple[int, int]]) -> list[int]:
    """`components` with every clock connection's source before its target (links: (source, target)), else in
    their order; ConfigurationError when the clock connections form a cycle."""
    ordered, placed = [], set()
    remaining = list(components)
    while remaining:
        ready = [c for c in remaining if not any(t == c and s in remaining and s != c for s, t in links)]
        if not ready:
            raise ConfigurationError("the clock connections form a cycle; this master activates clocks in the order "
                                     "of their connections (sources first)")
        ordered.append(ready[0])
        placed.add(ready[0])
        remaining.remove(ready[0])
    return ordered


def clock_events(slaves) -> list[dict]:
    """The output clocks' ticks of a run (results events), in time order."""
    return sorted((e for s in slaves for e in getattr(s, "fired", ())), key=lambda e: e["time"])
