"""The system file's schema (pydantic): every key and value a system file may hold (cosim.formats.system_file reads
the file; a file that cosim.formats.plainly_valid passes needs no schema, so pydantic loads only for files it
leaves to this schema).

Every key is checked: an unknown or misspelt one is refused in one line that names the file and the key
(`KEY = VALUE is not allowed; it must be ...`). Times are in s.
"""
from __future__ import annotations

from typing import Annotated, ClassVar, Optional, Union

from pydantic import BeforeValidator, Field, PlainValidator

from cosim.formats.experiment_block import ExperimentSpec
from cosim.formats.schema_errors import Wording
from cosim.formats.schema_types import Integer, Number, Schema, finite, one_of, wrong
from cosim.formats.signals_schema import Signal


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
