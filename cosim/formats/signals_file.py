"""The signals file: the small file beside an SSP that holds what SSP cannot express (input signals, the variables
to record, the step), its schema and its reader.

Format (YAML), for `system.ssp` by default `system.signals.yaml`:

    # phd-cosim signals file
    signals:                      # input 'component.variable' -> signal (see cosim.master.signals for the kinds)
      ctrl.q_des: {kind: step, time: 0.5, after: 1.0}
      plant.tau_dist: {kind: chirp, amplitude: 4.0, omega0: 4.0, omega1: 40.0, duration: 10.0}
    record: [plant.q, ctrl.tau]   # optional; default every output
    experiment: {step: 0.001}     # optional; what SSP 1.0 cannot say (keys as in the system file)

Every signal kind's fields are typed and ranged (a discriminated union on `kind`), unknown keys are refused with
close candidates, in one line naming the file and the key path. Numbers are finite [SI units of the input]; a
ramp that never ends leaves its duration out.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated, ClassVar, Literal, Optional, Union

import yaml
from pydantic import BeforeValidator, Discriminator, Field, PlainValidator, Tag, model_validator

from cosim.formats.schema_errors import validated
from cosim.formats.schema_types import (NonEmptyText, Number, Schema, describe, finite, one_of, refused,
                                        wrong)
from cosim.formats.experiment_block import Experiment, ExperimentSpec
from cosim.formats.yaml_files import load_yaml_file
from cosim.master.signals import signal_from_dict, signal_to_dict
from cosim.platform.did_you_mean import did_you_mean
from cosim.platform.tool_files import output_file

MAX_TABLE_POINTS = 10_000_000


class SignalsFileError(ValueError):
    """A signals file cannot be used; the message is one line naming the file and the key."""


def qualified(name) -> bool:
    """component.variable, both parts non-empty."""
    if not isinstance(name, str):
        return False
    component, dot, variable = name.partition(".")
    return bool(component and dot and variable)


def _input_name(name):
    if not qualified(name):
        raise refused(f"{name!r} is not an input name of the form component.variable")
    return name


def _recorded_name(name):
    if not qualified(name):
        raise refused(f"{describe(name)} is not a name of the form component.variable")
    return name


def _duration(value):
    """A ramp's duration as written: finite (a ramp that never ends leaves `duration` out; no non-finite number is
    read from a file)."""
    if not finite(value):
        raise wrong("a finite number (leave duration out for a ramp that never ends)", value)
    return value


InputName = Annotated[str, BeforeValidator(_input_name)]
RecordedName = Annotated[str, BeforeValidator(_recorded_name)]
Duration = Annotated[float, PlainValidator(_duration)]  # a ramp's; left out, it never ends (inf)
Numbers = Annotated[list[Number], Field(min_length=1, max_length=MAX_TABLE_POINTS)]


class _Signal(Schema):
    MISSING: ClassVar[str] = "a {kind} signal needs {key} (its fields: {keys})"


class Constant(_Signal):
    kind: Literal["constant"]
    value: Number


class Step(_Signal):
    kind: Literal["step"]
    time: Number
    after: Number
    before: Number = 0.0


class Ramp(_Signal):
    kind: Literal["ramp"]
    slope: Number
    start_time: Number = 0.0
    offset: Number = 0.0
    duration: Annotated[Duration, Field(ge=0)] = math.inf


class Sine(_Signal):
    kind: Literal["sine"]
    amplitude: Number
    omega: Number
    phase: Number = 0.0
    offset: Number = 0.0
    start_time: Number = 0.0


class Chirp(_Signal):
    kind: Literal["chirp"]
    amplitude: Number
    omega0: Number
    omega1: Number
    duration: Annotated[Number, Field(gt=0)]
    start_time: Number = 0.0
    sweep: one_of(("linear", "exponential")) = "linear"

    @model_validator(mode="after")
    def _exponential_needs_positive_omegas(self):
        if self.sweep == "exponential" and not (self.omega0 > 0 and self.omega1 > 0):
            raise refused(f"an exponential chirp needs omega0 > 0 and omega1 > 0, found {self.omega0!r}, "
                          f"{self.omega1!r}")
        return self


class Table(_Signal):
    """Inline times and values, or a csv file with an optional column."""

    kind: Literal["table"]
    times: Numbers = None
    values: Numbers = None
    csv: NonEmptyText = None
    column: NonEmptyText = None
    interpolation: one_of(("hold", "linear")) = "hold"

    @model_validator(mode="after")
    def _inline_or_csv(self):
        given = self.model_fields_set
        inline, from_csv = bool({"times", "values"} & given), "csv" in given
        if inline == from_csv:
            raise refused("a table needs times and values, or a csv file (with an optional column), not both")
        if inline:
            if not {"times", "values"} <= given:
                raise refused("a table needs both times and values")
            if len(self.times) != len(self.values):
                raise refused(f"times has {len(self.times)} entries but values has {len(self.values)}")
            for i in range(1, len(self.times)):
                if self.times[i] < self.times[i - 1]:
                    raise refused(f"{self.times[i]!r} is before {self.times[i - 1]!r}; times must not decrease",
                                  key=f"times[{i}]")
            if "column" in given:
                raise refused("only a table read from csv has a column", key="column")
        return self


KINDS = {"constant": Constant, "step": Step, "ramp": Ramp, "sine": Sine, "chirp": Chirp, "table": Table}


def _a_signal(spec):
    """A mapping with a known kind (the discriminator then picks its model)."""
    if not isinstance(spec, dict):
        raise refused(f"must be a mapping with a kind, e.g. {{kind: step, time: 0.5, after: 1.0}}, found "
                      f"{describe(spec)}")
    kind = spec.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        raise refused(f"{describe(kind)} is not a signal kind{did_you_mean(kind, KINDS)} (allowed: "
                      f"{', '.join(KINDS)})", key="kind")
    return spec


Signal = Annotated[Union[tuple(Annotated[model, Tag(f"<{kind}>")] for kind, model in KINDS.items())],
                   Discriminator(lambda spec: f"<{spec['kind']}>" if isinstance(spec, dict) else None),
                   BeforeValidator(_a_signal)]


class SignalsFile(Schema):
    """signals: input -> signal; record: names to record (each once); experiment: as in the system file."""

    MAPPING: ClassVar[str] = "a mapping with the keys signals, record and experiment"
    signals: Optional[dict[InputName, Signal]] = None
    record: Optional[list[RecordedName]] = None
    experiment: Optional[ExperimentSpec] = None

    @model_validator(mode="after")
    def _recorded_once(self):
        record = self.record or []
        twice = next((n for n in record if record.count(n) > 1), None)
        if twice is not None:
            raise refused(f"{twice} is listed twice", key="record")
        return self


def check_signals_data(data, where: str) -> None:
    """SignalsFileError for the first problem of a loaded signals file (None: an empty file)."""
    if data is not None:
        validated(SignalsFile, data, where, SignalsFileError)


def signals_file_for(ssp_path) -> Path:
    """The default signals file beside an SSP: X.ssp -> X.signals.yaml."""
    ssp_path = Path(ssp_path)
    return ssp_path.with_name(ssp_path.stem + ".signals.yaml")


def default_signals_file(ssp_path, allow_outside_paths: bool = False) -> Path | None:
    """The signals file loaded automatically beside an SSP, None when there is none. It came with the SSP, so it
    must be a regular file in the SSP's folder: a symbolic link out of it is refused unless allow_outside_paths."""
    path = signals_file_for(ssp_path)
    if not os.path.lexists(path):
        return None
    folder = Path(ssp_path).resolve().parent
    if not allow_outside_paths and not path.resolve().is_relative_to(folder):
        raise ValueError(f"{path}: the signals file beside the SSP leads outside its folder {folder} (a symbolic "
                         "link?); it is not read (--allow-outside-paths allows it)")
    if not path.is_file():
        raise ValueError(f"{path}: the signals file beside the SSP is not a regular file")
    return path


def _written(data: dict) -> dict:
    """A signal's data as a file holds it: a ramp that never ends (duration inf) without its duration."""
    if data.get("duration") == math.inf:
        data = {k: v for k, v in data.items() if k != "duration"}
    return data


SIGNALS_FILE_HEADER = "# phd-cosim signals file: input signals and recorded variables for the SSP beside it\n"


def check_signals_file_target(path) -> None:
    """The signals file beside an SSP is written only as a regular file of its own: a symbolic link there (planted,
    or left) is never followed, nor a device or folder written; ValueError names the path."""
    path = Path(path)
    if path.is_symlink():
        raise ValueError(f"{path}: is a symbolic link; the signals file beside the SSP is written as a file of its "
                         "own, never through a link: remove it or choose another --out")
    if path.exists() and not path.is_file():
        raise ValueError(f"{path}: exists and is not a regular file; remove it or choose another --out")


def remove_stale_signals_file(path) -> bool:
    """Remove a signals file this tool wrote earlier beside an SSP that now needs none (simulate would load it
    with the new SSP); True when one was removed. Anything else at the path is left as it is."""
    path = Path(path)
    if path.is_symlink() or not path.is_file():
        return False
    with open(path, "rb") as f:
        if f.read(len(SIGNALS_FILE_HEADER)) != SIGNALS_FILE_HEADER.encode():
            return False
    path.unlink()
    return True


def write_signals_file(path, signals: dict, record=(), experiment: dict | None = None) -> Path:
    """Write the signals file (see check_signals_file_target: never through a symbolic link)."""
    check_signals_file_target(path)
    data = {"signals": {target: _written(signal_to_dict(s)) for target, s in signals.items()}}
    if record:
        data["record"] = list(record)
    if experiment:
        data["experiment"] = dict(experiment)
    with output_file(path, "w") as f:
        f.write(SIGNALS_FILE_HEADER + yaml.safe_dump(data, sort_keys=False))
    return Path(path)


def read_signals_file(path, allow_outside_paths: bool = False) -> tuple[dict, tuple]:
    """(signals, record) from the file; a table's CSV path is relative to the file's folder and must stay in it
    (or below) unless allow_outside_paths (the user's explicit choice)."""
    path = Path(path)
    data = load_yaml_file(path, SignalsFileError)
    check_signals_data(data, str(path))  # types, ranges and keys of every signal, before anything runs
    data = data or {}
    signals = {}
    for target, spec in (data.get("signals") or {}).items():
        try:
            signals[target] = signal_from_dict(spec, base_dir=path.parent, allow_outside=allow_outside_paths)
        except (ValueError, OSError) as error:
            raise ValueError(f"{path}: signal for {target}: {error}") from None
    return signals, tuple(data.get("record") or ())


def signals_file_experiment(path):
    """The `experiment` mapping of a signals file (keys as in the system file) as an Experiment, empty when
    absent."""
    path = Path(path)
    data = load_yaml_file(path, SignalsFileError)
    check_signals_data(data, str(path))
    return Experiment(**((data or {}).get("experiment") or {}))
