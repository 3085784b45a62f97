"""FMI 2.0 plumbing shared by the project's pythonfmu slaves (standard library + pythonfmu). Each FMU bundles its
own copy under a per-model name (PHDController_fmi2_plumbing, ...; see cosim/fmus/build.py), because FMUs loaded into
one Python process share sys.modules.

A slave declares each variable once as a `Declared` row (name, type, causality, unit, range, description).
`register_declared` registers them with pythonfmu; `complete_model_description` adds to pythonfmu's XML what it
does not write: UnitDefinitions, `unit`/`min`/`max` on every variable, output dependencies and InitialUnknowns.
pythonfmu calls `to_xml()` only when it builds the FMU, so none of the XML work runs inside a simulation.
"""
from __future__ import annotations

import ctypes
import functools
import math
from dataclasses import dataclass, fields
from typing import Callable, Optional, Sequence
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

# Unit name -> SI base-unit exponents (FMI 2.0 BaseUnit attributes).
UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "s": {"s": 1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "kg.m2": {"kg": 1, "m": 2},
}

# Order of the children of fmiModelDescription in the FMI 2.0 schema.
_SCHEMA_ORDER = ["ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
                 "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure"]


@dataclass(frozen=True)
class Declared:
    """One FMU variable. causality: 'input' | 'output' | 'parameter'; kind: 'Real' | 'Integer'.

    Parameters are 'tunable' unless fixed=True. min/max are the inclusive bounds written to the XML (stricter
    checks, such as beta < 1, are the slave's job).
    """

    name: str
    causality: str
    description: str
    unit: str = "1"
    kind: str = "Real"
    min: Optional[float] = None
    max: Optional[float] = None
    fixed: bool = False


def register_declared(slave, declared: Sequence[Declared], on_parameter_set: Callable[[], None]) -> None:
    """Register every row with pythonfmu. Value references are the row positions (0, 1, ...).

    Setting a parameter stores the value and calls on_parameter_set(), so the slave can re-check its parameters.
    """
    slave._real_names, slave._real_setters = {}, {}
    for row in declared:
        causality = Fmi2Causality[row.causality]
        if row.causality == "parameter":
            variability = Fmi2Variability.fixed if row.fixed else Fmi2Variability.tunable
        elif row.kind == "Integer":
            variability = Fmi2Variability.discrete
        else:
            variability = Fmi2Variability.continuous
        setter = _parameter_setter(slave, row.name, on_parameter_set) if row.causality == "parameter" else None
        cls = Integer if row.kind == "Integer" else Real
        variable = cls(row.name, causality=causality, variability=variability, description=row.description,
                       setter=setter)
        slave.register_variable(variable)
        if row.kind == "Real":  # for the fast get_real / set_real of fmi2_entry_points
            slave._real_names[variable.value_reference] = row.name
            slave._real_setters[variable.value_reference] = setter


def _parameter_setter(slave, name: str, on_parameter_set: Callable[[], None]) -> Callable:
    def set_parameter(value):
        setattr(slave, name, value)
        on_parameter_set()
    return set_parameter


# Methods pythonfmu 0.7.0 calls on the slave through PyObject_CallMethod (and so through handle_py_exception).
ENTRY_POINTS = ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step", "terminate",
                "get_real", "get_integer", "get_boolean", "get_string", "set_real", "set_integer", "set_boolean",
                "set_string", "_get_fmu_state", "_set_fmu_state")


def _balance_pythonfmu_release(slave) -> None:
    """pythonfmu 0.7.0 releases its references to the slave class, the slave and its log queue once when a slave
    method raises (handle_py_exception -> cleanPyObject) and again when the instance is freed, because
    cleanPyObject does not clear its pointers. That double release frees live objects and crashes the host later.
    Giving pythonfmu one more reference to each, per exception, balances it."""
    for obj in (type(slave), slave, slave.log_queue):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))


def _get_real(self, vrs):
    """pythonfmu's get_real without its per-variable isinstance checks and getter lambdas (a plain loop: the
    cheapest form for the one to five variables a master reads per call)."""
    names, values = self._real_names, []
    for vr in vrs:
        name = names.get(vr)
        if name is None:
            raise TypeError(f"variable with valueReference={vr} is not a Real")
        values.append(getattr(self, name))
    return values


def _set_real(self, vrs, values):
    """pythonfmu's set_real likewise; vrs and values have the same length (pythonfmu passes both from nvr), and
    values[i] is ~0.1 us cheaper per call than zip(vrs, values) for the one or two inputs set per step."""
    names, setters, i = self._real_names, self._real_setters, 0
    for vr in vrs:
        name = names.get(vr)
        if name is None:
            raise TypeError(f"variable with valueReference={vr} is not a Real")
        setter = setters[vr]
        if setter is None:
            setattr(self, name, values[i])
        else:
            setter(values[i])
        i += 1


# The entry points called once or more per step, by the form of their arguments (pythonfmu's names): their guards
# take exactly these, because a guard of (self, *args) costs about 0.2 us more per call than a fixed-argument one.
_PER_STEP_FORM = {"do_step": "step", "get_real": "get", "get_integer": "get", "get_boolean": "get",
                  "get_string": "get", "set_real": "set", "set_integer": "set", "set_boolean": "set",
                  "set_string": "set"}


def _guard(method, form):
    """method wrapped so that an exception escaping it balances pythonfmu's release first, then propagates."""
    if form == "step":
        def guarded(self, current_time, step_size):
            try:
                return method(self, current_time, step_size)
            except BaseException:
                _balance_pythonfmu_release(self)
                raise
    elif form == "get":
        def guarded(self, vrs):
            try:
                return method(self, vrs)
            except BaseException:
                _balance_pythonfmu_release(self)
                raise
    elif form == "set":
        def guarded(self, vrs, values):
            try:
                return method(self, vrs, values)
            except BaseException:
                _balance_pythonfmu_release(self)
                raise
    else:
        def guarded(self, *args):
            try:
                return method(self, *args)
            except BaseException:
                _balance_pythonfmu_release(self)
                raise
    return functools.wraps(method)(guarded)


def survives_exceptions(cls):
    """Class decorator: an exception escaping any FMI entry point still becomes fmi2Fatal with its message logged,
    but no longer corrupts the host's memory (see _balance_pythonfmu_release)."""
    for name in ENTRY_POINTS:
        setattr(cls, name, _guard(getattr(cls, name), _PER_STEP_FORM.get(name)))
    cls.to_xml = _marked_to_xml(cls.to_xml)
    return cls


def _marked_to_xml(to_xml):
    """Wrap a slave's to_xml (called when the FMU is built) to write the marker hosts read to know that the slave
    survives its exceptions: <VendorAnnotations><Tool name="phd-cosim"><SurvivesExceptions/>."""
    @functools.wraps(to_xml)
    def marked(self, *args, **kwargs):
        root = to_xml(self, *args, **kwargs)
        annotations = root.find("VendorAnnotations")
        if annotations is None:
            annotations = Element("VendorAnnotations")
            later = [i for i, child in enumerate(root) if _SCHEMA_ORDER.index(child.tag) >
                     _SCHEMA_ORDER.index("VendorAnnotations")]
            root.insert(later[0] if later else len(root), annotations)
        SubElement(SubElement(annotations, "Tool", name="phd-cosim"), "SurvivesExceptions")
        return root
    return marked


def fmi2_entry_points(cls):
    """Class decorator for slaves that register their variables with register_declared: fast Real access, and
    every entry point guarded as by survives_exceptions."""
    cls.get_real, cls.set_real = _get_real, _set_real
    return survives_exceptions(cls)


class CheckedParameters:
    """A slave's parameters as one frozen dataclass with a check() method, rebuilt from the slave's attributes and
    checked again after any change. A refusal is logged at error status, naming the instance, and re-raised:
    pythonfmu then returns fmi2Fatal and the host survives."""

    def __init__(self, slave, defaults):
        self._slave, self._type = slave, type(defaults)
        self.names = tuple(f.name for f in fields(defaults))
        self._value, self._changed = defaults, True
        for name in self.names:
            setattr(slave, name, getattr(defaults, name))

    def mark_changed(self) -> None:
        self._changed = True

    def current(self):
        if self._changed:
            try:
                self._value = self._type(**{name: getattr(self._slave, name) for name in self.names}).check()
            except ValueError as error:
                self._slave.log(f"{self._slave.instance_name}: {error}", Fmi2Status.error)
                raise
            self._changed = False
        return self._value


def non_finite_input(slave, names: Sequence[str]) -> str:
    """'' when every named input of the slave is finite, else a sentence naming the first bad one and its value."""
    for name in names:
        value = getattr(slave, name)
        if not math.isfinite(value):
            return f"input {name} = {value!r} is not finite; inputs must be finite numbers"
    return ""


def complete_model_description(root: Element, declared: Sequence[Declared],
                               output_dependencies: dict[str, Sequence[str]],
                               initial_dependencies: dict[str, Sequence[str]]) -> Element:
    """Add units, ranges, UnitDefinitions, Outputs dependencies and InitialUnknowns to pythonfmu's XML root.

    output_dependencies: output name -> inputs it depends on at a communication point (direct feedthrough).
    initial_dependencies: output name -> inputs and exact parameters it depends on in initialization mode.
    """
    index = {row.name: i + 1 for i, row in enumerate(declared)}  # ModelStructure indices are 1-based
    by_name = {row.name: row for row in declared}
    for variable in root.find("ModelVariables"):
        row = by_name[variable.get("name")]
        typed = variable.find(row.kind)
        if row.kind == "Real":
            typed.set("unit", row.unit)
        if row.min is not None:
            typed.set("min", _number(row.min, row.kind))
        if row.max is not None:
            typed.set("max", _number(row.max, row.kind))

    units = Element("UnitDefinitions")
    for name in sorted({row.unit for row in declared if row.kind == "Real"}):
        unit = SubElement(units, "Unit", name=name)
        SubElement(unit, "BaseUnit", {k: str(v) for k, v in UNITS[name].items()})
    root.append(units)

    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = SubElement(structure, "Outputs")
    initial = SubElement(structure, "InitialUnknowns")
    for row in declared:
        if row.causality != "output":
            continue
        SubElement(outputs, "Unknown", index=str(index[row.name]),
                   dependencies=" ".join(str(index[n]) for n in output_dependencies.get(row.name, ())))
        SubElement(initial, "Unknown", index=str(index[row.name]),
                   dependencies=" ".join(str(index[n]) for n in initial_dependencies.get(row.name, ())))
    if len(initial) == 0:
        structure.remove(initial)
        structure.remove(outputs)

    children = sorted(list(root), key=lambda e: _SCHEMA_ORDER.index(e.tag))
    for child in list(root):
        root.remove(child)
    root.extend(children)
    return root


def _number(value: float, kind: str) -> str:
    return str(int(value)) if kind == "Integer" else f"{value:.17g}"
