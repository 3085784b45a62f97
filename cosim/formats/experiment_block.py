"""The `experiment` block of system and signals files: a run's defaults [s] where the file gives them."""
from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field

from cosim.formats.schema_types import Number, Schema, one_of
from cosim.formats.experiment_defaults import Experiment  # noqa: F401 - read with the spec by the file readers
from cosim.master.algorithms import ALGORITHM_NAMES


class ExperimentSpec(Schema):
    """start_time, stop_time [s]; step, output_interval > 0 [s]; algorithm one of ALGORITHM_NAMES."""

    MAPPING: ClassVar[str] = "a mapping with the keys ['algorithm', 'output_interval', 'start_time', 'step', " \
                             "'stop_time']"
    start_time: Number = None
    stop_time: Number = None
    step: Annotated[Number, Field(gt=0)] = None
    algorithm: one_of(ALGORITHM_NAMES) = None
    output_interval: Annotated[Number, Field(gt=0)] = None
