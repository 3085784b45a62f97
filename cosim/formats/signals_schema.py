"""The signals file's schema (pydantic): every signal kind's fields typed and ranged (a discriminated union on
`kind`), the recorded names, the experiment block. cosim.formats.signals_file reads the file and loads this module
only for a file that cosim.formats.plainly_valid does not pass; the system file's schema uses Signal too."""
from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal, Optional, Union

from pydantic import BeforeValidator, Discriminator, Field, PlainValidator, Tag, model_validator

from cosim.formats.experiment_block import ExperimentSpec
from cosim.formats.plainly_valid import MAX_TABLE_POINTS, qualified
from cosim.formats.schema_types import NonEmptyText, Number, Schema, describe, finite, one_of, refused, wrong
from cosim.platform.did_you_mean import did_you_mean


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
