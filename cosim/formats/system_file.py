"""The system file (`system.yaml`): your own FMUs coupled without writing Python, and its reader.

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
(`KEY = VALUE is not allowed; it must be ...`). Times are in s. The schema (cosim.formats.system_schema, pydantic)
is loaded only for a file that the plain look of cosim.formats.plainly_valid does not pass: a file that is fine
is read without pydantic, and every refusal is the schema's.
"""
from __future__ import annotations

from pathlib import Path

from cosim.formats.experiment_defaults import Experiment
from cosim.formats.plainly_valid import plainly_valid_system
from cosim.formats.yaml_files import load_yaml_file
from cosim.master.signals import signal_from_dict
from cosim.master.system import Component, Connection, System
from cosim.platform.bounded_read import regular_file_problem


class SystemFileError(ValueError):
    """A system file that cannot be used; the message names the file and the key."""


def check_system_data(data, where: str) -> None:
    """SystemFileError for the first problem of a loaded system file, in the schema's words."""
    if not plainly_valid_system(data):
        from cosim.formats.schema_errors import validated
        from cosim.formats.system_schema import SYSTEM_WORDING, SystemSpec

        validated(SystemSpec, data, where, SystemFileError, SYSTEM_WORDING)


def read_system_file(path) -> tuple[System, Experiment]:
    """(System, Experiment) from a system file; FMU paths are relative to the file's folder."""
    path = Path(path)
    data = load_yaml_file(path, SystemFileError)  # the reader of every YAML file: alias bombs, depth, 1.2 numbers
    check_system_data(data, str(path))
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
