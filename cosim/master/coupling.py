"""Connections compiled for one run: which outputs feed which inputs, in what order components go.

Each component has one list of published variables: its connected Real outputs and its recorded Reals, read in one
batched read; its recorded Integers (Enumerations) and Booleans are read by one reader per kind (`record_groups`),
and `record_types` gives each recorded column its dtype (float64, int32, bool, as fmpy). `Coupling.pull(i)` sets
component i's connected inputs from its sources' published values, reading a source again only after it stepped
(`mark_stepped`); the recorder reads the same values. Integer and Boolean outputs connect to inputs of the same type
(no gain or offset). Orders come from the dependencies of each variable (cosim.master.dependencies): `step_order`
for Gauss-Seidel, `init_groups` for initialization, `settle` for the inputs set again after a macro step, `broken`
for the connections of a real algebraic loop that take the value of the previous communication point.
"""
from __future__ import annotations

import warnings
from collections import Counter

import numpy as np

from cosim.master.dependencies import Wire, component_groups, settle_pulls, variable_cycles
from cosim.errors import ConfigurationError, SimulationError
from cosim.master.fmi.variable_types import INTEGER_RANGES, storage_of
from cosim.master.fmu_interface import FmuInstance
from cosim.master.system import System, split_name
from cosim.platform.wording import article

# FMI type -> accessor kind (the FMI 3.0 integer types and Float32 go through the discrete accessors: Python ints
# or floats, one get or set call per exact type; Float64 stays on the Real path)
DISCRETE = {"Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
            **{t: "Integer" for t in INTEGER_RANGES if t != "Int32"}, "Float32": "Float32", "String": "String",
            "Binary": "Binary"}
TEXT = ("String", "Binary")  # connected between FMI 3.0 components only (as Python str / bytes)
# FMI type -> the dtype of its recorded column (fmpy's: FMI 2.0 Enumerations are Integers, Booleans numpy bools)
RECORD_DTYPES = {"Real": np.dtype(np.float64), "Integer": np.dtype(np.int32), "Enumeration": np.dtype(np.int32),
                 "Boolean": np.dtype(np.bool_), "Float32": np.dtype(np.float32), "Int8": np.dtype(np.int8),
                 "UInt8": np.dtype(np.uint8), "Int16": np.dtype(np.int16), "UInt16": np.dtype(np.uint16),
                 "UInt32": np.dtype(np.uint32), "Int64": np.dtype(np.int64), "UInt64": np.dtype(np.uint64)}

FMPY_ORDER = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2}
# fmpy's column order for FMI 3.0 (Enumerations among the Int64s)
FMPY3_ORDER = {t: k for k, t in enumerate(("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                                           "Int64", "UInt64", "Boolean"))}
FMPY3_ORDER["Enumeration"] = FMPY3_ORDER["Int64"]


def _record_order(v) -> int | None:
    """Where fmpy puts v's column among a model's recorded outputs (None: fmpy records no column of its type)."""
    if hasattr(v, "storage"):  # an FMI 3.0 variable (cosim.master.fmi.variable_types)
        return FMPY3_ORDER.get(v.storage)
    return FMPY_ORDER.get(v.type)


def record_dtype(v) -> np.dtype | None:
    """The dtype of v's recorded column, as fmpy's (FMI 3.0 Enumeration: int64), or None when it is not recorded."""
    if hasattr(v, "storage") and v.storage == "Enumeration":
        return np.dtype(np.int64)
    return RECORD_DTYPES.get(v.type)


def default_record(component: str, variables) -> list[str]:
    """`component.variable` for every output of a recordable type among `variables` (model description order), as
    fmpy records by default: the Reals, then the Integers and Enumerations, then the Booleans, each group in the
    given order. An output named `time` is recorded too: its column is `component.time`, apart from the result's
    `time` column (the simulation time), where fmpy's unprefixed columns have no room for it and drop it."""
    outputs = [v for v in variables if v.causality == "output" and _record_order(v) is not None
               and record_dtype(v) is not None and not getattr(v, "shape", ())]
    return [f"{component}.{v.name}" for v in sorted(outputs, key=_record_order)]


def _same_values(out, inp) -> bool:
    """Whether a discrete connection carries a value unchanged: the same exact type at both ends (FMI 2.0 Integer
    and Enumeration, FMI 3.0 Int32 and Enumeration meet as before)."""
    pair = {storage_of(out), storage_of(inp)}
    return len(pair) == 1 or pair <= {"Int32", "Enumeration"}


def clock_link_checked(c, out, inp) -> str:
    """The target clock's name of a connection with a Clock at one end, checked: an output clock feeds a triggered
    input clock (Clock to Clock, no gain or offset); else ConfigurationError naming both ends and their types."""
    out_type, inp_type = storage_of(out), storage_of(inp)
    if out_type != "Clock" or inp_type != "Clock":
        raise ConfigurationError(f"connection {c.source} -> {c.target}: {article(out_type)} output and "
                                 f"{article(inp_type)} input; a clock connection joins an output Clock to a "
                                 "triggered input Clock")
    variability = getattr(inp, "intervalVariability", None)
    if variability != "triggered":
        raise ConfigurationError(f"connection {c.source} -> {c.target}: the input Clock is a {variability} clock; "
                                 "an output Clock activates a triggered input Clock only (the master ticks periodic "
                                 "ones itself)")
    if (c.gain, c.offset) != (1.0, 0.0):
        raise ConfigurationError(f"connection {c.source} -> {c.target}: gain = {c.gain!r}, offset = {c.offset!r}; a "
                                 "clock connection allows only gain 1, offset 0")
    return inp.name


class AlgebraicLoopWarning(UserWarning):
    """A loop of direct feedthrough between components is broken at a named connection (one step of lag)."""


class Coupling:
    def __init__(self, system: System, slaves: list[FmuInstance], record: list[str],
                 algorithm: str = "gauss-seidel"):
        self.slaves = slaves
        self.algorithm = algorithm  # named in the algebraic-loop warning
        index = {s.name: i for i, s in enumerate(slaves)}
        published: list[list[str]] = [[] for _ in slaves]  # per component, its connected and recorded variables
        slot_of: list[dict[str, int]] = [{} for _ in slaves]  # per component, variable -> its place in published

        def slot(component: int, variable: str) -> int:  # a dict, not list.index: linear in the recorded columns
            if variable not in slot_of[component]:
                slot_of[component][variable] = len(published[component])
                published[component].append(variable)
            return slot_of[component][variable]

        connected: set[tuple[int, str]] = set()  # (target, input) already wired
        wiring: list[list[tuple]] = [[] for _ in slaves]   # per target, (input, source, output slot, gain, offset)
        discrete: list[list[tuple]] = [[] for _ in slaves]  # per target, (source, its reader, writer of the input)
        self.wires: list[Wire] = []
        self.clock_links: list[tuple] = []  # (source, its output clock, target, its triggered input clock)
        for c in system.connections:
            (sc, sv), (tc, tv) = split_name(c.source), split_name(c.target)
            for comp in (sc, tc):
                if comp not in index:
                    raise ConfigurationError(f"connection {c.source} -> {c.target}: no component named {comp!r}")
            source, target = slaves[index[sc]], slaves[index[tc]]
            out, inp = source.variable(sv, "output"), target.variable(tv, "input")
            if "Clock" in (storage_of(out), storage_of(inp)):
                if (index[tc], tv) in connected:
                    raise ConfigurationError(f"input clock {c.target} is connected twice")
                connected.add((index[tc], tv))
                self.clock_links.append((index[sc], sv, index[tc], clock_link_checked(c, out, inp)))
                continue
            if out.unit and inp.unit and out.unit != inp.unit:
                raise ConfigurationError(f"connection {c.source} -> {c.target}: unit {out.unit!r} does not match "
                                         f"{inp.unit!r}")
            if (index[tc], tv) in connected:
                raise ConfigurationError(f"input {c.target} is connected twice")
            connected.add((index[tc], tv))
            if out.type == "Real" and inp.type == "Real":
                wiring[index[tc]].append((tv, index[sc], slot(index[sc], sv), c.gain, c.offset))
            elif out.type in TEXT and out.type == inp.type and not (
                    hasattr(out, "storage") and hasattr(inp, "storage")):
                raise ConfigurationError(f"connection {c.source} -> {c.target}: {article(out.type)} connection needs "
                                         "FMI 3.0 components at both ends (this master connects FMI 2.0 numbers and "
                                         "Booleans only)")
            elif (out.type in DISCRETE and DISCRETE.get(inp.type) == DISCRETE[out.type]
                  and _same_values(out, inp)):
                if (c.gain, c.offset) != (1.0, 0.0):
                    raise ConfigurationError(f"connection {c.source} -> {c.target}: gain = {c.gain!r}, offset = "
                                             f"{c.offset!r}; {article(out.type)} connection allows only gain 1, offset 0")
                discrete[index[tc]].append((index[sc], source.discretes_out([sv]), target.discretes_in([tv])))
            else:
                fmi3 = hasattr(out, "storage") or hasattr(inp, "storage")  # FMI 3.0 names the exact types
                out_type, inp_type = (storage_of(out), storage_of(inp)) if fmi3 else (out.type, inp.type)
                raise ConfigurationError(f"connection {c.source} -> {c.target}: {article(out_type)} output can only "
                                         f"feed an input of the same type, not {inp_type}")
            self.wires.append(Wire(index[sc], sv, index[tc], tv, f"{c.source} -> {c.target}"))
        self.record_slots = []  # per recorded column: (component, slot in its published Reals) or (None, position)
        self.record_types = []  # per recorded column: its numpy dtype (RECORD_DTYPES)
        grouped: dict[tuple[int, str], list[str]] = {}  # (component, accessor kind) -> its recorded discretes
        counts = Counter(record)
        for qualified in record:
            component, variable = split_name(qualified)
            if component not in index:
                raise ConfigurationError(f"recorded variable {qualified}: no component named {component!r}")
            if counts[qualified] > 1:
                raise ConfigurationError(f"recorded variable {qualified} is named {counts[qualified]} times; "
                                         "each column once")
            slave = slaves[index[component]]
            v = slave.variable(variable)
            kind = v.type
            if record_dtype(v) is None:
                raise ConfigurationError(f"recorded variable {qualified} is {article(kind)}; only numbers are recorded")
            self.record_types.append(record_dtype(v))
            if kind in DISCRETE:
                group = DISCRETE[kind] if kind in ("Integer", "Enumeration", "Boolean") else storage_of(v)
                grouped.setdefault((index[component], group), []).append(variable)
                self.record_slots.append((None, (index[component], group, variable)))
                continue
            self.record_slots.append((index[component], slot(index[component], variable)))
        # the recorded Integers (Enumerations) and Booleans: one reader per component and kind, read at every row;
        # a discrete column's slot is its position in the readers' values one after another
        self.record_groups = [(i, slaves[i].discretes_out(names)) for (i, _), names in grouped.items()]
        position, start = {}, 0
        for (i, kind), names in grouped.items():
            position.update({(i, kind, v): start + k for k, v in enumerate(names)})
            start += len(names)
        self.record_slots = [(i, slot if i is not None else position[slot]) for i, slot in self.record_slots]
        self.outputs = [s.reals_out(names) for s, names in zip(slaves, published)]
        self.inputs = [s.reals_in([w[0] for w in wires]) for s, wires in zip(slaves, wiring)]
        self.wiring = [[(j, *w[1:]) for j, w in enumerate(wires)] for wires in wiring]
        self._fresh = [False] * len(slaves)
        self._values = [None] * len(slaves)
        self.multiples = [c.step_multiple for c in system.components]
        self._single_rate, self._everyone = all(k == 1 for k in self.multiples), list(range(len(slaves)))
        self.discrete = discrete
        self.connected_inputs = {f"{slaves[w.target].name}.{w.input}" for w in self.wires}
        self._plan_orders()

    def _plan_orders(self) -> None:
        slaves, wires, n = self.slaves, self.wires, len(self.slaves)
        stepping = [s.direct_dependencies(initialization=False) for s in slaves]
        self.init_groups = component_groups(n, wires, [s.direct_dependencies(initialization=True) for s in slaves])
        self.init_order = [c for group in self.init_groups for c in group]
        self.step_order = [c for group in component_groups(n, wires, stepping) for c in group]
        position = {c: p for p, c in enumerate(self.step_order)}
        loops = variable_cycles(wires, stepping)
        loop_of = {variable: k for k, loop in enumerate(loops) for variable in loop}  # loops are disjoint (SCCs)
        self.broken = [w for w in wires if position[w.source] >= position[w.target]
                       and loop_of.get((w.source, w.output), -1) == loop_of.get((w.target, w.input), -2)]
        self.settle = settle_pulls(self.step_order, wires, stepping, set(self.broken))
        cuts: list[list[str]] = [[] for _ in loops]  # per loop, its broken connections (wire order)
        for w in self.broken:
            cuts[loop_of[(w.source, w.output)]].append(w.label)
        for loop, cut in zip(loops, cuts):
            names = ", ".join(f"{slaves[c].name}.{v}" for c, v in loop)
            how = (f"Gauss-Seidel breaks it at {', '.join(cut)} (that input takes the value of the previous "
                   "communication point)" if self.algorithm == "gauss-seidel" else
                   f"{self.algorithm} does not solve it (every input takes the value of the previous communication "
                   "point)")
            warnings.warn(AlgebraicLoopWarning(
                f"algebraic loop between communication points through {names}: {how}"), stacklevel=3)

    def forget_values(self) -> None:
        """Forget every published value read (a new run of the same instances begins: cosim.master.prepared_run)."""
        self._fresh = [False] * len(self.slaves)
        self._values = [None] * len(self.slaves)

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

    def cached(self, i: int) -> list | None:
        """Component i's published values if they were read since it last stepped (or its inputs changed), else
        None (for a loop that keeps them elsewhere: cosim.master.compiled_loop)."""
        return self._values[i] if self._fresh[i] else None

    def cache(self, i: int, values: list | None) -> None:
        """Take `values`, read elsewhere, as component i's published values now; None: read them when needed."""
        self._fresh[i] = values is not None
        if values is not None:
            self._values[i] = values

    def gather(self, i: int) -> None:
        """Compute component i's connected inputs (gain * source output + offset) without setting them."""
        target = self.inputs[i].values
        outputs_of = self.outputs_of
        for j, src, slot, gain, offset in self.wiring[i]:
            target[j] = gain * outputs_of(src)[slot] + offset
        for _, reader, writer in self.discrete[i]:
            writer.values[0] = reader.get()[0]

    def send(self, i: int) -> None:
        """Set component i's inputs computed by gather(i)."""
        if self.wiring[i]:
            self.inputs[i].set()
        for _, _, writer in self.discrete[i]:
            writer.set()
        self._fresh[i] = False  # outputs with direct feedthrough have changed

    def pull(self, i: int) -> None:
        """Set component i's connected inputs: gain * source output + offset."""
        wiring = self.wiring[i]
        if wiring:
            target = self.inputs[i].values
            outputs_of = self.outputs_of
            for j, src, slot, gain, offset in wiring:
                target[j] = gain * outputs_of(src)[slot] + offset
            self.inputs[i].set()
            self._fresh[i] = False
        if self.discrete[i]:
            self.gather(i)
            self.send(i)

    def published_values(self, components) -> list[float]:
        """Every published Real of the given components, read now (for fixed-point iteration)."""
        values = []
        for i in components:
            self._fresh[i] = False
            values.extend(self.outputs_of(i))
            values.extend(reader.get()[0] for j in range(len(self.slaves)) for source, reader, _ in self.discrete[j]
                          if source == i)
        return values

    def loop_variables(self, components) -> str:
        """'a.y, b.u, ...': the connections between the given components, for messages."""
        members = set(components)
        return ", ".join(w.label for w in self.wires if w.source in members and w.target in members)
