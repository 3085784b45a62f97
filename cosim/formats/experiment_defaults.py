"""A run's defaults as a file gives them (an FMU's DefaultExperiment, a system or signals file's `experiment`
block), without the schema that reads the blocks (cosim.formats.experiment_block, pydantic): opening an FMU needs
this alone."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Experiment:
    """Defaults for a run [s]; None where the file does not say. solver, rtol, atol, rk4_step: how model-exchange
    components are integrated (cosim.master.integrators.SolverOptions)."""

    start_time: float | None = None
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    output_interval: float | None = None
    solver: str | None = None
    rtol: float | None = None
    atol: float | None = None
    rk4_step: float | None = None
    # the default step [s] as a function of (start, stop) [s], where it depends on the run's length (fmpy's output
    # interval for FMI 3.0 co-simulation and for model exchange); taken when neither an option nor `step` gives one
    step_rule: Callable[[float, float], float | None] | None = None

    def default_step(self, start: float, stop: float | None) -> float | None:
        """`step`, else the rule's step for a run from start to stop [s]."""
        if self.step is not None or self.step_rule is None or stop is None:
            return self.step
        return self.step_rule(start, stop)
