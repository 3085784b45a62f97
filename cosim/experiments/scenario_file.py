"""The schemas of the paper's scenario kinds (step, stability, frequency, hysteresis): every key known, every value
of the right type and range, refused by file and key before any run. Times in s, inertias in kg m^2, frequencies
in rad/s unless a key says Hz. The start-value mappings (plant, controller, cases' pd and phd, settings) hold FMU
variables: their names and types are checked against the FMUs (cosim.experiments.start_values)."""
from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field, PlainValidator, model_validator

from cosim.errors import ScenarioError
from cosim.formats.schema_errors import validated
from cosim.formats.schema_types import (Flag, Integer, NonEmptyText, Number, Schema, StartValues, finite, one_of,
                                        refused, wrong)
from cosim.master.algorithms import ALGORITHM_NAMES
from cosim.master.time_grid import MAX_STEPS, TooManySteps, bounded_steps
from cosim.platform.did_you_mean import did_you_mean

MAX_COUNT = 1000           # frequencies, inertias, cases, settings
MAX_ITERATIONS = 60        # bisection halvings (2**-60 of the bracket is below double precision)

Positive = Annotated[Number, Field(gt=0)]


def steps_fit(duration: float, step: float, key: str) -> None:
    """At most MAX_STEPS macro steps in a run of `duration` [s] at `step` [s]."""
    try:
        bounded_steps(0.0, duration, step)  # the project's one bound (cosim.master.time_grid)
    except TooManySteps:
        raise refused(f"{duration!r} s / {step!r} s is {duration / step:.3g} steps; at most {MAX_STEPS:.0e} per run",
                      key=key)


class Simulation(Schema):
    """step and stop_time [s] of each run; the co-simulation algorithm."""

    step: Positive
    stop_time: Positive
    algorithm: one_of(ALGORITHM_NAMES) = "gauss-seidel"

    @model_validator(mode="after")
    def _bounded_steps(self):
        steps_fit(self.stop_time, self.step, None)
        return self


class _Scenario(Schema):
    name: NonEmptyText
    description: NonEmptyText = None
    expect: object = None  # checked by cosim.checks (its own schema)


def _inertia(value):
    """An entry of `inertias` [kg m^2], refused as inertias[i].value."""
    if not finite(value):
        raise wrong("a finite number", value, key="value")
    if value <= 0:
        raise wrong("> 0", value, key="value")
    return value


class PD(StartValues):
    k: Positive
    b: Positive


class PHD(StartValues):
    """k and beta, or match_pd: true to compute them from the case's PD gains (eqs. 12-13)."""

    match_pd: Flag = False
    k: Positive = None
    beta: Number = None

    @model_validator(mode="before")
    @classmethod
    def _gains_or_match(cls, data):
        if isinstance(data, dict):
            for key in data:
                if key != "match_pd" and isinstance(key, str) and did_you_mean(key, ["match_pd"]):
                    raise refused("unknown key; did you mean 'match_pd'?", key=key)
            if data.get("match_pd", False) is False:
                missing = [key for key in ("k", "beta") if key not in data]
                if len(missing) == 2:
                    raise refused("needs k and beta, or match_pd: true to compute them (eqs. 12-13)")
                if missing:
                    raise wrong("a finite number", None, key=missing[0])
        return data


class Printed(Schema):
    """The paper's printed gains of a case, shown beside the computed ones."""

    MAPPING: ClassVar[str] = "a mapping like {k: 1288.0, beta: 0.57}"
    k: Number = None
    beta: Number = None


class Case(Schema):
    name: NonEmptyText
    pd: PD
    phd: PHD
    printed: Printed = None
    expect: object = None

    @model_validator(mode="before")
    @classmethod
    def _named(cls, data):
        if not isinstance(data, dict) or not isinstance(data.get("name"), str):
            raise refused("must be a mapping with a name")
        return data


def entries(model, maximum: int = MAX_COUNT):
    return Annotated[list[model], Field(min_length=1, max_length=maximum)]


class StepScenario(_Scenario):
    kind: Literal["step"]
    nominal_inertia: Positive
    inertias: entries(Annotated[float, PlainValidator(_inertia)])
    target: Number
    simulation: Simulation
    plant: StartValues = None
    controller: StartValues = None
    cases: entries(Case)


class Settle(Schema):
    """band [fraction of the step] and window [s] of the settling test."""

    band: Positive
    window: Positive


class Search(Schema):
    """A bisection bracket [low, high] and its number of halvings."""

    low: Annotated[Number, Field(ge=0.0)]
    high: Positive
    iterations: Annotated[Integer, Field(ge=1, le=MAX_ITERATIONS)]

    @model_validator(mode="after")
    def _high_above_low(self):
        if self.high <= self.low:
            raise refused("must be above low", key="high")
        return self


class StabilityScenario(_Scenario):
    kind: Literal["stability"]
    inertia: Positive
    target: Number
    simulation: Simulation
    settle: Settle
    plant: StartValues = None
    controller: StartValues = None
    controllers: dict[NonEmptyText, StartValues]
    bandwidth_hz: Search
    delay_s: Search


class FrequencyController(StartValues):
    k: Positive
    beta: Number


# a prescribed sine's physical range (hysteresis loops, the frequency scenario's position input): omega [rad/s] from
# 1e-3 (a period of 1.7 h) to 1e6 (6.3 us, beyond any joint actuator), amplitude [rad] up to 1e3 (160 turns);
# outside them the run's times or torques leave what a joint controller is tested on (omega 1e-300: a period of
# 6e300 s; amplitude 1e300: torques beyond float range)
SINE_OMEGA = (1e-3, 1e6)
SINE_AMPLITUDE = 1e3
Omega = Annotated[Number, Field(ge=SINE_OMEGA[0], le=SINE_OMEGA[1])]
Amplitude = Annotated[Number, Field(gt=0, le=SINE_AMPLITUDE)]


class Omegas(Schema):
    start: Omega = Field(alias="from")
    end: Omega = Field(alias="to")
    count: Annotated[Integer, Field(ge=1, le=MAX_COUNT)]


class PositionInput(Schema):
    """Sine inputs of amplitude [rad] at `count` log-spaced frequencies [rad/s]."""

    amplitude: Amplitude
    omegas: Omegas
    samples_per_period: Annotated[Integer, Field(ge=8)]
    periods: Annotated[Integer, Field(ge=1)]

    @model_validator(mode="after")
    def _bounded_steps(self):
        if self.samples_per_period * self.periods > MAX_STEPS:
            raise refused(f"{self.samples_per_period} samples x {self.periods} periods is more than {MAX_STEPS:.0e} "
                          "steps per run", key="samples_per_period")
        return self


class Band(Schema):
    start: Positive = Field(alias="from")
    end: Positive = Field(alias="to")


class TorqueInput(Schema):
    """A chirp torque [N m] from omega0 to omega1 [rad/s] over duration [s], analysed in segments of nperseg."""

    amplitude: Positive
    omega0: Positive
    omega1: Positive
    duration: Positive
    step: Positive
    nperseg: Annotated[Integer, Field(ge=16)]
    band: Band
    ideal_plant: StartValues = None
    hardware_plant: StartValues = None
    hardware_controller: StartValues = None

    @model_validator(mode="after")
    def _segments_fit(self):
        steps_fit(self.duration, self.step, "duration")
        if self.nperseg > self.duration / self.step:
            raise refused(f"{self.nperseg} is longer than the run's {self.duration / self.step:.0f} samples",
                          key="nperseg")
        return self


class FrequencyScenario(_Scenario):
    kind: Literal["frequency"]
    controller: FrequencyController
    inertia: Positive
    position_input: PositionInput
    torque_input: TorqueInput


class Setting(StartValues):
    MAPPING: ClassVar[str] = "a mapping with a name"
    name: NonEmptyText

    @model_validator(mode="before")
    @classmethod
    def _named(cls, data):
        if not isinstance(data, dict) or not isinstance(data.get("name"), str):
            raise refused("must be a mapping with a name")
        return data


class HysteresisScenario(_Scenario):
    kind: Literal["hysteresis"]
    amplitude: Amplitude
    omega: Omega
    samples_per_period: Annotated[Integer, Field(ge=8, le=MAX_STEPS)]
    settings: entries(Setting)


SCHEMAS = {"step": StepScenario, "stability": StabilityScenario, "frequency": FrequencyScenario,
           "hysteresis": HysteresisScenario}


def check_scenario(data: dict, source: str) -> None:
    """ScenarioError (one line naming the file and the key) for the first problem of a paper scenario file."""
    validated(SCHEMAS[data["kind"]], data, source, ScenarioError)
