"""The `experiment` block of system and signals files: a run's defaults [s] where the file gives them."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar

from pydantic import Field

from cosim.formats.schema_types import Number, Schema, one_of
from cosim.master.algorithms import ALGORITHM_NAMES



@dataclass(frozen=True)
class Experiment:
    """Defaults for a run [s]; None where the file does not say."""

    start_time: float | None = None
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    output_interval: float | None = None


class ExperimentSpec(Schema):
    """start_time, stop_time [s]; step, output_interval > 0 [s]; algorithm one of ALGORITHM_NAMES."""

    MAPPING: ClassVar[str] = "a mapping with the keys ['algorithm', 'output_interval', 'start_time', 'step', " \
                             "'stop_time']"
    start_time: Number = None
    stop_time: Number = None
    step: Annotated[Number, Field(gt=0)] = None
    algorithm: one_of(ALGORITHM_NAMES) = None
    output_interval: Annotated[Number, Field(gt=0)] = None
