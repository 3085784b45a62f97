"""The system file (`system.yaml`): your own FMUs coupled without writing Python.

    # phd-cosim system file
    components:                       # instance name -> FMU (path relative to this file) and start values
      ctrl:  {fmu: PHDController.fmu, start: {law: 2, k: 30.0, b: 1.83}}
      plant: {fmu: ArmPlant.fmu, start: {J: 0.187}, step_multiple: 1}
    connections:                      # output -> input, optional gain and offset: to = gain*from + offset
      - {from: plant.q_meas, to: ctrl.q}
      - {from: ctrl.tau, to: plant.tau_cmd, gain: 1.0, offset: 0.0}
    signals:                          # unconnected input -> signal (the kinds of the signals file)
      ctrl.q_des: {kind: step, time: 0.0, after: 1.0}
    record: [plant.q, "ctrl.*"]       # optional; glob patterns allowed; default every Real output
    experiment: {start_time: 0.0, stop_time: 2.0, step: 0.001, algorithm: gauss-seidel, output_interval: 0.001}

Every key is checked: an unknown or misspelt one is refused in one line that names the file and the key.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from cosim.master.signals import signal_from_dict
from cosim.master.system import Component, Connection, System

TOP_KEYS = {"components", "connections", "signals", "record", "experiment"}
COMPONENT_KEYS = {"fmu", "start", "step_multiple"}
CONNECTION_KEYS = {"from", "to", "gain", "offset"}
EXPERIMENT_KEYS = {"start_time", "stop_time", "step", "algorithm", "output_interval"}


class SystemFileError(ValueError):
    """A system file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Experiment:
    """Defaults for a run [s]; None where the file does not say."""

    start_time: float | None = None
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    output_interval: float | None = None


def _keys(where: str, data, allowed: set, required: set = frozenset()) -> dict:
    if not isinstance(data, dict):
        raise SystemFileError(f"{where}: expected a mapping with the keys {sorted(allowed)}, found "
                              f"{type(data).__name__} {data!r}")
    unknown = sorted(set(map(str, data)) - allowed)
    if unknown:
        raise SystemFileError(f"{where}: unknown key {unknown[0]!r}; allowed: {sorted(allowed)}")
    missing = sorted(required - set(data))
    if missing:
        raise SystemFileError(f"{where}: the key {missing[0]!r} is missing")
    return data


def _number(where: str, value, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value or \
            (positive and not value > 0):
        raise SystemFileError(f"{where} = {value!r} is not allowed; it must be a {'positive ' * positive}number")
    return float(value)


def _name(where: str, value) -> str:
    if not isinstance(value, str) or value.count(".") < 1 or value.startswith("."):
        raise SystemFileError(f"{where} = {value!r} is not allowed; it must be 'component.variable'")
    return value


def read_system_file(path) -> tuple[System, Experiment]:
    """(System, Experiment) from a system file; FMU paths are relative to the file's folder."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise SystemFileError(f"{path}: not valid YAML: {' '.join(str(error).split())}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise SystemFileError(f"{path}: cannot be read: {error}") from None
    data = _keys(str(path), data, TOP_KEYS, {"components"})
    components_data = data["components"]
    if not isinstance(components_data, dict) or not components_data:
        raise SystemFileError(f"{path}: components must be a non-empty mapping name -> {{fmu: ..., start: ...}}")
    components = []
    for name, spec in components_data.items():
        where = f"{path}: components.{name}"
        spec = _keys(where, spec, COMPONENT_KEYS, {"fmu"})
        if not isinstance(spec["fmu"], str):
            raise SystemFileError(f"{where}.fmu = {spec['fmu']!r} is not allowed; it must be a path")
        fmu = Path(spec["fmu"])
        fmu = fmu if fmu.is_absolute() else path.parent / fmu
        if not fmu.is_file():
            raise SystemFileError(f"{where}.fmu: {fmu} does not exist")
        start = spec.get("start") or {}
        if not isinstance(start, dict):
            raise SystemFileError(f"{where}.start must be a mapping variable -> value, found {start!r}")
        for variable, value in start.items():
            if isinstance(value, bool) or not isinstance(value, (int, float, str)):
                raise SystemFileError(f"{where}.start.{variable} = {value!r} is not allowed; it must be a number, "
                                      "true/false or a string")
        try:
            components.append(Component(str(name), fmu, dict(start), spec.get("step_multiple", 1)))
        except ValueError as error:
            raise SystemFileError(f"{where}: {error}") from None
    connections = []
    connections_data = data.get("connections") or []
    if not isinstance(connections_data, list):
        raise SystemFileError(f"{path}: connections must be a list of {{from: comp.output, to: comp.input}}")
    for i, spec in enumerate(connections_data):
        where = f"{path}: connections[{i}]"
        spec = _keys(where, spec, CONNECTION_KEYS, {"from", "to"})
        connections.append(Connection(_name(f"{where}.from", spec["from"]), _name(f"{where}.to", spec["to"]),
                                      _number(f"{where}.gain", spec.get("gain", 1.0)),
                                      _number(f"{where}.offset", spec.get("offset", 0.0))))
    signals = {}
    signals_data = data.get("signals") or {}
    if not isinstance(signals_data, dict):
        raise SystemFileError(f"{path}: signals must be a mapping comp.input -> {{kind: ..., ...}}")
    for target, spec in signals_data.items():
        where = f"{path}: signals.{target}"
        if not isinstance(spec, dict):
            raise SystemFileError(f"{where} must be a mapping with a 'kind'")
        try:
            signals[_name(where, target)] = signal_from_dict(spec, base_dir=path.parent)
        except (ValueError, OSError) as error:
            raise SystemFileError(f"{where}: {error}") from None
    record = data.get("record") or []
    if not isinstance(record, list) or not all(isinstance(r, str) for r in record):
        raise SystemFileError(f"{path}: record must be a list of 'component.variable' names or patterns")
    experiment = _keys(f"{path}: experiment", data.get("experiment") or {}, EXPERIMENT_KEYS)
    numbers = {key: _number(f"{path}: experiment.{key}", value, positive=key in ("step", "output_interval"))
               for key, value in experiment.items() if key != "algorithm"}
    algorithm = experiment.get("algorithm")
    if algorithm is not None and algorithm not in ("gauss-seidel", "jacobi"):
        raise SystemFileError(f"{path}: experiment.algorithm = {algorithm!r} is not known; choose 'gauss-seidel' "
                              "or 'jacobi'")
    return (System(components=tuple(components), connections=tuple(connections), record=tuple(record),
                   signals=signals), Experiment(algorithm=algorithm, **numbers))
