"""The `experiment` block of system and signals files: a run's defaults [s] where the file gives them."""
from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import Field

from cosim.formats.schema_types import Number, Schema, one_of
from cosim.formats.experiment_defaults import Experiment  # noqa: F401 - read with the spec by the file readers
from cosim.master.algorithm_names import ALGORITHM_NAMES
from cosim.master.integrators import SOLVERS


class ExperimentSpec(Schema):
    """start_time, stop_time [s]; step, output_interval > 0 [s]; algorithm one of ALGORITHM_NAMES; solver one of
    SOLVERS, rtol in (0, 1), atol > 0, rk4_step > 0 [s] (model-exchange components, cosim.master.integrators)."""

    MAPPING: ClassVar[str] = "a mapping with the keys ['algorithm', 'atol', 'output_interval', 'rk4_step', " \
                             "'rtol', 'solver', 'start_time', 'step', 'stop_time']"
    start_time: Number = None
    stop_time: Number = None
    step: Annotated[Number, Field(gt=0)] = None
    algorithm: one_of(ALGORITHM_NAMES) = None
    output_interval: Annotated[Number, Field(gt=0)] = None
    solver: one_of(SOLVERS) = None
    rtol: Annotated[Number, Field(gt=0, lt=1)] = None
    atol: Annotated[Number, Field(gt=0)] = None
    rk4_step: Annotated[Number, Field(gt=0)] = None
