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

Every tick off the grid is a communication point: the grid's points plus every periodic clock's ticks between them
(`extra_points`, counted exactly) may not exceed time_grid.MAX_STEPS, refused in one line (`points_bounded`) before
any instance for declared (constant) intervals, before the first step for fixed and tunable ones; the pieces a run
actually takes (announced time events, early returns too) are counted as they come. The run's stop flag (signals,
timeout) is seen between pieces as between macro steps. Clock connections in a cycle (a self-loop too) are refused
by name before any instance (`clock_cycle_problem`).
"""
from __future__ import annotations

from fractions import Fraction
from math import gcd

from cosim.errors import ConfigurationError, SimulationError
from cosim.master.fmi import declared_clock_periods
from cosim.master.fmi.files import open_fmu
from cosim.master.system import split_name
from cosim.master.time_grid import MAX_STEPS, close, exact, off_grid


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


def extra_points(interval: Fraction, shift: Fraction, start: Fraction, stop: Fraction, step: Fraction) -> int:
    """How many ticks start + shift + k*interval (k >= 0) of a periodic clock fall in [start, stop] [s] off the
    grid start + n*step: the communication points it adds to the grid's. Exact (a tick is on the grid when
    (shift + k*interval) / step is a whole number: a linear congruence in k), whatever the sizes."""
    if interval <= 0 or shift > stop - start:
        return 0
    ticks = (stop - start - shift) // interval + 1  # k = 0 .. ticks-1
    a, b = interval / step, shift / step  # tick k on the grid: k*a + b whole
    modulus = a.denominator * b.denominator // gcd(a.denominator, b.denominator)
    coefficient, constant = a.numerator * (modulus // a.denominator), b.numerator * (modulus // b.denominator)
    g = gcd(coefficient, modulus)  # coefficient*k = -constant (mod modulus)
    if constant % g:
        return int(ticks)
    period = modulus // g
    first = (-constant // g) * pow(coefficient // g, -1, period) % period if period > 1 else 0
    on_grid = (ticks - 1 - first) // period + 1 if first < ticks else 0
    return int(ticks - on_grid)


def _count_text(count: int) -> str:
    """A count as digits, or as a power of ten when it has more than 15 of them."""
    from decimal import Decimal

    return str(count) if count < 10 ** 15 else f"about {Decimal(count):.3e}"


def points_bounded(clocks, start: float, stop: float, step: float, n_steps: int) -> None:
    """ConfigurationError (one line) when the grid's n_steps macro steps of `step` [s] from start to stop [s] and
    the ticks off the grid of `clocks` ((component, PeriodicClock) with its interval known) make more than
    MAX_STEPS communication points; the clock with the most ticks is named."""
    s, e, h = exact(start), exact(stop), exact(step)
    counted = [(extra_points(c.exact_interval, c.exact_shift, s, e, h), name, c) for name, c in clocks
               if c.exact_interval is not None and c.exact_shift is not None]
    total = n_steps + sum(count for count, _, _ in counted)
    if total <= MAX_STEPS:
        return
    count, name, clock = max(counted, key=lambda item: item[0])
    raise ConfigurationError(f"{name}: clock {clock.name} has interval {float(clock.interval)!r} s (shift "
                             f"{float(clock.shift)!r} s), so from {start!r} to {stop!r} s it ticks "
                             f"{_count_text(count)} times between the grid points; with the {n_steps} macro steps "
                             f"that is {_count_text(total)} communication points, at most {MAX_STEPS} "
                             f"({MAX_STEPS:.0e}) per run (the clock's interval is too small for the run, or the run "
                             "too long)")


def ticks_checked_before_run(system, step: float, start_time: float | None = None, stop_time: float | None = None,
                             n_steps: int | None = None) -> None:
    """Before any instance exists: the clock connections form no cycle (clock_cycle_problem); every clock whose
    interval the model description declares (constant periodic clocks) must tick on the grid of `step` [s] (its
    component's step_multiple * step), or every component must take variable steps in a single-rate system; and
    with start_time, stop_time [s] and n_steps given, the grid's points and those clocks' ticks off it are at most
    MAX_STEPS (points_bounded); ConfigurationError (one line) otherwise."""
    described = [(c, _described(c)) for c in system.components]
    problem = clock_cycle_problem(system, {c.name: md for c, md in described})
    if problem:
        raise ConfigurationError(problem)
    blockers = blockers_of((c.name, md is None or declared_variable_steps(md, c.interface), c.step_multiple)
                           for c, md in described)
    declared = [(component, clock) for component, md in described if md is not None
                for clock in declared_clock_periods(component.name, component.fmu)]
    for component, clock in declared if blockers else ():
        if off_grid(clock.exact_interval, clock.exact_shift, step * component.step_multiple):
            raise ConfigurationError(split_refused(component.name, clock.name, clock.interval, clock.shift,
                                                   step * component.step_multiple, blockers))
    if None not in (start_time, stop_time, n_steps):
        points_bounded([(component.name, clock) for component, clock in declared], start_time, stop_time, step,
                       n_steps)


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

    def __init__(self, coupling, step: float, signals=None, start: float | None = None, stop: float | None = None,
                 n_steps: int | None = None):
        slaves, multiples = coupling.slaves, coupling.multiples
        self.coupling, self.signals, self.step = coupling, signals, step
        self.points_left = MAX_STEPS - (n_steps or 0)  # the pieces beyond the grid's this run may still take
        self.blockers = blockers_of((s.name, s.can_vary_step, k) for s, k in zip(slaves, multiples))
        links = getattr(coupling, "clock_links", [])
        for slave in slaves:
            if hasattr(slave, "targets"):
                slave.targets = {}  # wired for this run only
        for source, output, target, clock in links:
            slaves[source].targets.setdefault(output, []).append((slaves[target], clock))
        self.timed = [s for s in slaves if getattr(s, "EVENT_MODE", False)]
        sources = [i for i, s in enumerate(slaves) if getattr(s, "output_clocks", None)]
        self.order = clock_order(sources, [(source, target) for source, _, target, _ in links],
                                 [f"{slaves[s].name}.{o} -> {slaves[t].name}.{c}" for s, o, t, c in links])
        self.sources = [slaves[i] for i in self.order]
        self.probing = [s for s in self.sources if getattr(s, "early_allowed", False)]
        if self.blockers:
            for slave, k in zip(slaves, multiples):
                for clock in getattr(slave, "clocks", ()) if slave in self.timed else ():
                    if off_grid(clock.exact_interval, clock.exact_shift, step * k):
                        raise ConfigurationError(split_refused(slave.name, clock.name, clock.interval, clock.shift,
                                                               step * k, self.blockers))
        if None not in (start, stop, n_steps):  # the intervals read in Initialization Mode too
            points_bounded([(slave.name, clock) for slave in self.timed for clock in getattr(slave, "clocks", ())],
                           start, stop, step, n_steps)

    @classmethod
    def of(cls, coupling, step: float, signals=None, start: float | None = None, stop: float | None = None,
           n_steps: int | None = None) -> "EventPoints | None":
        """The run's EventPoints (its communication points bounded when start, stop [s] and n_steps are given), or
        None when no component runs in Event Mode."""
        if not any(getattr(s, "EVENT_MODE", False) for s in coupling.slaves):
            return None
        return cls(coupling, step, signals, start, stop, n_steps)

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

    def splitting(self, take, between=None):
        """take(n, t, h, t_end), taken in pieces that end at the events inside (t, t_end); between(t) is called at
        each boundary inside the step before the next piece (the run's stop flag: it may raise there). A run whose
        pieces pass MAX_STEPS communication points (time events announced, early returns: not known before) is a
        SimulationError at the boundary that would pass it."""
        def take_in_pieces(n: int, t: float, h: float, t_end: float) -> None:
            start = t
            while True:
                if start != t and between is not None:
                    between(start)
                self.events_at(start)
                point = self.next_inside(start, t_end)
                if point is None:
                    take(n, start, t_end - start if start != t else h, t_end)
                    return
                self.points_left -= 1
                if self.points_left < 0:
                    raise SimulationError(f"the run passed {MAX_STEPS} ({MAX_STEPS:.0e}) communication points at "
                                          f"t = {point!r} s (grid points, clock ticks and time events between them); "
                                          "at most that many per run")
                take(n, start, point - start, point)
                start = point
        return take_in_pieces


def clock_order(components: list[int], links: list[tuple[int, int]], names: list[str] | None = None) -> list[int]:
    """`components` with every clock connection's source before its target (links: (source, target)), else in
    their order; ConfigurationError (naming the cycle's connections, `names[i]` the text of links[i]) when the clock
    connections form a cycle, a component's output clock to its own input clock too."""
    cycle = find_cycle(links)
    if cycle:
        raise ConfigurationError(cycle_message([names[i] if names else f"{links[i][0]} -> {links[i][1]}"
                                                for i in cycle]))
    ordered, remaining = [], list(components)
    while remaining:
        ready = [c for c in remaining if not any(t == c and s in remaining for s, t in links)]
        ordered.append(ready[0])
        remaining.remove(ready[0])
    return ordered


def find_cycle(links: list[tuple]) -> list[int]:
    """The positions in `links` ((source, target) pairs of nodes) of the edges of one cycle, in its order (a
    self-loop is one), or [] when there is none."""
    edges: dict = {}
    for i, (source, target) in enumerate(links):
        edges.setdefault(source, []).append((target, i))
    state: dict = {}  # node -> 1 on the path, 2 done
    for root in list(edges):
        if state.get(root):
            continue
        path, stack = [], [(root, iter(edges.get(root, ())))]
        state[root] = 1
        while stack:
            node, children = stack[-1]
            for target, i in children:
                if state.get(target) == 1:  # back to a node on the path: the cycle is path from it, then i
                    starts = [k for k, j in enumerate(path) if links[j][0] == target]
                    return path[starts[0]:] + [i] if starts else [i]
                if not state.get(target):
                    state[target] = 1
                    path.append(i)
                    stack.append((target, iter(edges.get(target, ()))))
                    break
            else:
                state[node] = 2
                stack.pop()
                if path:
                    path.pop()
    return []


def cycle_message(connections: list[str]) -> str:
    """The one line refusing clock connections in a cycle, naming them."""
    return (f"the clock connections form a cycle: {', '.join(connections)}; this master activates clocks in the "
            "order of their connections (sources first), so no clock connection may lead back to its own component")


def system_clock_cycle(system) -> str | None:
    """clock_cycle_problem of `system`, its FMUs' model descriptions read here (before any instance)."""
    return clock_cycle_problem(system, {c.name: _described(c) for c in system.components})


def clock_cycle_problem(system, descriptions: dict) -> str | None:
    """The cycle_message of `system`'s clock connections (those whose ends are Clock variables of the model
    descriptions `descriptions`: component name -> md, None for one that cannot be read), or None."""
    clocks = {name: {v.name for v in md.modelVariables if v.type == "Clock"} for name, md in descriptions.items()
              if md is not None}
    links, texts = [], []
    for c in system.connections:
        (source, output), (target, clock) = split_name(c.source), split_name(c.target)
        if output in clocks.get(source, ()) and clock in clocks.get(target, ()):
            links.append((source, target))
            texts.append(f"{c.source} -> {c.target}")
    cycle = find_cycle(links)
    return cycle_message([texts[i] for i in cycle]) if cycle else None


def clock_events(slaves) -> list[dict]:
    """The output clocks' ticks of a run (results events), in time order."""
    return sorted((e for s in slaves for e in getattr(s, "fired", ())), key=lambda e: e["time"])
