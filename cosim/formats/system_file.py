"""The system file (`system.yaml`): your own FMUs coupled without writing Python; its schema and its reader.

    # phd-cosim system file
    components:                       # instance name -> FMU (path relative to this file) and start values
      ctrl:  {fmu: PHDController.fmu, start: {law: 2, k: 30.0, b: 1.83}}
      plant: {fmu: ArmPlant.fmu, start: {J: 0.187}, step_multiple: 1}
    connections:                      # output -> input, optional gain and offset: to = gain*from + offset
      - {from: plant.q_meas, to: ctrl.q}
      - {from: ctrl.tau, to: plant.tau_cmd, gain: 1.0, offset: 0.0}
    signals:                          # unconnected input -> signal (the kinds of the signals file)
      ctrl.q_des: {kind: step, time: 0.0, after: 1.0}
    record: [plant.q, "ctrl.*"]       # optional; glob patterns allowed; default every output
    experiment: {start_time: 0.0, stop_time: 2.0, step: 0.001, algorithm: gauss-seidel, output_interval: 0.001}

Every key is checked: an unknown or misspelt one is refused in one line that names the file and the key
(`KEY = VALUE is not allowed; it must be ...`). Times are in s.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, ClassVar, Optional, Union

from pydantic import BeforeValidator, Field, PlainValidator

from cosim.formats.experiment_block import Experiment, ExperimentSpec
from cosim.formats.schema_errors import Wording, validated
from cosim.formats.schema_types import Integer, Number, Schema, finite, one_of, wrong
from cosim.formats.signals_file import Signal
from cosim.formats.yaml_files import load_yaml_file
from cosim.master.signals import signal_from_dict
from cosim.master.system import Component, Connection, System
from cosim.platform.bounded_read import regular_file_problem


class SystemFileError(ValueError):
    """A system file that cannot be used; the message names the file and the key."""


def _value(key: str, value, allowed: str, choices=None) -> str:
    if choices:
        return f"{key} = {value!r} is not known; choose {' or '.join(repr(c) for c in choices)}"
    if not key:
        return f"expected {allowed}, found {type(value).__name__} {value!r}"
    return f"{key} = {value!r} is not allowed; it must be {'a positive number' if allowed == '> 0' else allowed}"


def _unknown(parent: str, key, allowed) -> str:
    return f"{parent + ': ' if parent else ''}unknown key {key!r}; allowed: {sorted(map(str, allowed))}"


SYSTEM_WORDING = Wording(value=_value, unknown=_unknown)


def _name(value):
    if not isinstance(value, str) or value.count(".") < 1 or value.startswith("."):
        raise wrong("'component.variable'", value)
    return value


def _path(value):
    if not isinstance(value, str):
        raise wrong("a path", value)
    return value


def _start_value(value):
    """A number (finite: the FMU's variable takes a float or a 32-bit int), true/false or a string."""
    if not (isinstance(value, (bool, str)) or finite(value)):
        raise wrong("a number, true/false or a string", value)
    return value


Name = Annotated[str, BeforeValidator(_name)]
Positive = Annotated[Number, Field(gt=0)]
StartValue = Annotated[Union[bool, int, float, str], PlainValidator(_start_value)]


class _Part(Schema):
    MISSING: ClassVar[str] = "the key {key!r} is missing"


class ComponentSpec(_Part):
    MAPPING: ClassVar[str] = "a mapping with the keys ['event_mode', 'fmu', 'interface', 'start', 'step_multiple']"
    fmu: Annotated[str, BeforeValidator(_path)]
    start: Optional[dict[str, StartValue]] = None
    step_multiple: Annotated[Integer, Field(ge=1)] = 1
    interface: one_of(("co-simulation", "model-exchange")) = None  # None: co-simulation when the FMU has it
    event_mode: Optional[bool] = None  # an FMI 3.0 FMU without clocks in Event Mode (cosim.master.system.Component)


class ConnectionSpec(_Part):
    MAPPING: ClassVar[str] = "a mapping with the keys ['from', 'gain', 'offset', 'to']"
    source: Name = Field(alias="from")
    target: Name = Field(alias="to")
    gain: Number = 1.0
    offset: Number = 0.0


class SystemSpec(_Part):
    MAPPING: ClassVar[str] = "a mapping with the keys ['components', 'connections', 'experiment', 'record', " \
                             "'signals']"
    components: Annotated[dict[str, ComponentSpec], Field(min_length=1)]
    connections: Optional[list[ConnectionSpec]] = None
    signals: Optional[dict[Name, Signal]] = None
    record: Optional[list[str]] = None
    experiment: Optional[ExperimentSpec] = None


def read_system_file(path) -> tuple[System, Experiment]:
    """(System, Experiment) from a system file; FMU paths are relative to the file's folder."""
    path = Path(path)
    data = load_yaml_file(path, SystemFileError)  # the reader of every YAML file: alias bombs, depth, 1.2 numbers
    validated(SystemSpec, data, str(path), SystemFileError, SYSTEM_WORDING)
    components = []
    for name, spec in data["components"].items():
        where = f"{path}: components.{name}"
        if not str(spec["fmu"]).strip():  # Path("") is ".", the file's own folder
            raise SystemFileError(f"{where}.fmu: is empty; give the path of an .fmu file")
        fmu = Path(spec["fmu"])
        fmu = fmu if fmu.is_absolute() else path.parent / fmu
        problem = regular_file_problem(fmu)
        if problem:
            raise SystemFileError(f"{where}.fmu: {fmu} {problem}")
        try:
            components.append(Component(str(name), fmu, dict(spec.get("start") or {}), spec.get("step_multiple", 1),
                                        spec.get("interface"), bool(spec.get("event_mode") or False)))
        except ValueError as error:
            raise SystemFileError(f"{where}: {error}") from None
    connections = [Connection(spec["from"], spec["to"], float(spec.get("gain", 1.0)), float(spec.get("offset", 0.0)))
                   for spec in data.get("connections") or []]
    signals = {}
    for target, spec in (data.get("signals") or {}).items():
        try:
            signals[target] = signal_from_dict(spec, base_dir=path.parent)
        except (ValueError, OSError) as error:
            raise SystemFileError(f"{path}: signals.{target}: {error}") from None
    experiment = data.get("experiment") or {}
    words = ("algorithm", "solver")
    numbers = {key: float(value) for key, value in experiment.items() if key not in words}
    return (System(components=tuple(components), connections=tuple(connections), record=tuple(data.get("record")
                                                                                                or ()),
                   signals=signals), Experiment(**{key: experiment.get(key) for key in words}, **numbers))
