"""What cosim.checks adds to scenario files, checked when a scenario is loaded: the `expect:` blocks of every kind
and the schema of `kind: system` (an SSP whose step response is measured)."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BeforeValidator, model_validator

from cosim.errors import ScenarioError
from cosim.experiments.loader import ScenarioKind, register_file_check, register_kind
from cosim.experiments.scenario_file import Simulation, _Scenario
from cosim.formats.schema_errors import validated
from cosim.formats.schema_types import Number, Schema, wrong
from cosim.formats.signals_file import Signal, qualified
from cosim.checks.spec import read_expectations


def _variable(value):
    if not qualified(value):
        raise wrong("a variable named component.variable", value)
    return value


def _ssp(value):
    if not isinstance(value, str) or not value:
        raise wrong("the path of an .ssp file (relative to this file)", value)
    return value


Variable = Annotated[str, BeforeValidator(_variable)]


class Response(Schema):
    """The measured step: `variable` goes from 0 towards `target` (its unit); `torque` is recorded beside it."""

    variable: Variable
    target: Number
    torque: Variable = None

    @model_validator(mode="after")
    def _non_zero_step(self):
        if self.target == 0:
            raise wrong("a finite non-zero number (the step size from 0)", self.target, key="target")
        return self


class SystemScenario(_Scenario):
    kind: Literal["system"]
    ssp: Annotated[str, BeforeValidator(_ssp)]
    set: dict[Variable, Number] = None
    signals: dict[Variable, Signal] = None
    simulation: Simulation
    response: Response


def _check_system(data: dict, source: str) -> None:
    validated(SystemScenario, data, source, ScenarioError)
    folder = Path(source).resolve().parent
    ssp = folder / data["ssp"]
    if not ssp.resolve().is_relative_to(folder):  # a scenario from elsewhere reads nothing outside its folder
        raise ScenarioError(f"{source}: ssp: {data['ssp']!r} leads outside the scenario's folder {folder}; only SSP "
                            "files in that folder or below are read")
    if not ssp.is_file():
        raise ScenarioError(f"{source}: ssp: {data['ssp']!r}: no such file ({ssp})")


# an SSP with a step response to check; the `expect:` blocks of every scenario file but sweeps (theirs: sweep.spec)
register_kind("system", ScenarioKind(("name", "ssp", "simulation", "response"), _check_system))
register_file_check(read_expectations)
