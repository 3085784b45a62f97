"""Connections compiled for one run: which outputs feed which inputs, in what order components go.

Each component has one list of published variables: its connected outputs and its recorded variables, read in
one fmi2GetReal. `Coupling.pull(i)` sets component i's connected inputs from its sources' published values,
reading a source again only after it stepped (`mark_stepped`); the recorder reads the same values.
"""
from __future__ import annotations

from graphlib import CycleError, TopologicalSorter

from .slave import ConfigurationError, DiscreteAccess, FmuSlave, SimulationError
from .system import System, split_name


class Coupling:
    def __init__(self, system: System, slaves: list[FmuSlave], record: list[str]):
        self.slaves = slaves
        index = {s.name: i for i, s in enumerate(slaves)}
        published: list[list[str]] = [[] for _ in slaves]  # per component, its connected and recorded variables
        wiring: list[list[tuple]] = [[] for _ in slaves]   # per target, (input, source, output slot, gain, offset)
        for c in system.connections:
            (sc, sv), (tc, tv) = split_name(c.source), split_name(c.target)
            for comp in (sc, tc):
                if comp not in index:
                    raise ConfigurationError(f"connection {c.source} -> {c.target}: no component named {comp!r}")
            source, target = slaves[index[sc]], slaves[index[tc]]
            out, inp = source.variable(sv, "output"), target.variable(tv, "input")
            if out.type != "Real" or inp.type != "Real":
                raise ConfigurationError(f"connection {c.source} -> {c.target}: only Real variables can be "
                                         f"connected ({out.type} -> {inp.type})")
            if out.unit and inp.unit and out.unit != inp.unit:
                raise ConfigurationError(f"connection {c.source} -> {c.target}: unit {out.unit!r} does not match "
                                         f"{inp.unit!r}")
            if any(w[0] == tv for w in wiring[index[tc]]):
                raise ConfigurationError(f"input {c.target} is connected twice")
            if sv not in published[index[sc]]:
                published[index[sc]].append(sv)
            wiring[index[tc]].append((tv, index[sc], published[index[sc]].index(sv), c.gain, c.offset))
        self.record_slots = []  # per recorded column: (component, slot in its published Reals) or (None, reader)
        for qualified in record:
            component, variable = split_name(qualified)
            if component not in index:
                raise ConfigurationError(f"recorded variable {qualified}: no component named {component!r}")
            slave = slaves[index[component]]
            kind = slave.variable(variable).type
            if kind in ("Integer", "Enumeration", "Boolean"):
                reader = DiscreteAccess(slave, [slave.variable(variable).valueReference],
                                        "Boolean" if kind == "Boolean" else "Integer")
                self.record_slots.append((None, reader))
                continue
            if kind != "Real":
                raise ConfigurationError(f"recorded variable {qualified} is a {kind}; only numbers are recorded")
            names = published[index[component]]
            if variable not in names:
                names.append(variable)
            self.record_slots.append((index[component], names.index(variable)))
        self.outputs = [s.reals_out(names) for s, names in zip(slaves, published)]
        self.inputs = [s.reals_in([w[0] for w in wires]) for s, wires in zip(slaves, wiring)]
        self.wiring = [[(j, *w[1:]) for j, w in enumerate(wires)] for wires in wiring]
        self._fresh = [False] * len(slaves)
        self._values = [None] * len(slaves)
        self.multiples = [c.step_multiple for c in system.components]
        self._single_rate, self._everyone = all(k == 1 for k in self.multiples), list(range(len(slaves)))
        self.connected_inputs = {f"{slaves[i].name}.{w[0]}" for i, wires in enumerate(wiring) for w in wires}
        self.step_order = self._order(system, feedthrough=True)
        self.init_order = self._order(system, feedthrough=False)

    def due(self, n: int) -> list[int]:
        """Components that step at macro step n."""
        if self._single_rate:
            return self._everyone
        return [i for i, k in enumerate(self.multiples) if n % k == 0]

    def mark_stepped(self, i: int) -> None:
        """Component i stepped or its inputs changed: read its published values again when next needed."""
        self._fresh[i] = False

    def outputs_of(self, i: int):
        """Component i's published values now; a NaN is refused with the variable's name and the time."""
        if not self._fresh[i]:
            values = self.outputs[i].get()[: self.outputs[i].n]
            total = sum(values)  # NaN if any value is (or for inf + -inf, sorted out below): one cheap test
            if total != total:
                for name, value in zip(self.outputs[i].names, values):
                    if value != value:
                        raise SimulationError(f"{self.slaves[i].name}.{name} is NaN at t = {self.slaves[i].time!r} s")
            self._values[i] = values
            self._fresh[i] = True
        return self._values[i]

    def pull(self, i: int) -> None:
        """Set component i's connected inputs: gain * source output + offset."""
        wiring = self.wiring[i]
        if wiring:
            target = self.inputs[i].values
            outputs_of = self.outputs_of
            for j, src, slot, gain, offset in wiring:
                target[j] = gain * outputs_of(src)[slot] + offset
            self.inputs[i].set()
            self._fresh[i] = False  # outputs with direct feedthrough have changed

    def _order(self, system: System, feedthrough: bool) -> list[int]:
        """Components so that each comes after the sources of inputs its outputs depend on (direct feedthrough
        at communication points, or in initialization mode); declaration order breaks ties."""
        index = {s.name: i for i, s in enumerate(self.slaves)}
        depends = {i: set() for i in range(len(self.slaves))}
        edges = {}
        for c in system.connections:
            (sc, sv), (tc, tv) = split_name(c.source), split_name(c.target)
            target = self.slaves[index[tc]]
            unknowns = target.md.outputs if feedthrough else (target.md.initialUnknowns or target.md.outputs)
            for u in unknowns:
                needs = u.dependencies if u.dependencies is not None else target.md.modelVariables
                if any(d.name == tv for d in needs):
                    depends[index[tc]].add(index[sc])
                    edges.setdefault((index[sc], index[tc]), f"{c.source} -> {c.target} -> {tc}.{u.variable.name}")
        sorter = TopologicalSorter(depends)
        try:
            sorter.prepare()
        except CycleError as error:
            cycle = error.args[1]
            path = [edges.get((a, b), "") for a, b in zip(cycle, cycle[1:])]
            where = "between communication points" if feedthrough else "in initialization"
            raise ConfigurationError(f"algebraic loop {where}: " + "; ".join(p for p in path if p)) from None
        order = []
        while sorter.is_active():
            ready = sorted(sorter.get_ready())
            order.extend(ready)
            sorter.done(*ready)
        return order
