"""The schema of a `kind: sweep` scenario file: every key known (did-you-mean on typos), every value of the right
type and range, one line naming the file and the key before any run starts. Times in s.

Parameters vary FMU variables (`component.variable`) or the special names in SPECIAL_PARAMETERS: a grid (the
full product), zipped lists (moving together) and sampled ranges (random, lhs). Sizes are bounded before anything
is built: at most MAX_RUNS runs of at most MAX_STEPS macro steps."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, ClassVar, Literal, Union

from pydantic import AfterValidator, BeforeValidator, Discriminator, Field, Tag, model_validator

from cosim.errors import ScenarioError
from cosim.formats.schema_errors import validated
from cosim.formats.schema_types import (Flag, Integer, Number, Schema, StartValues, Text, describe, finite, one_of,
                                        refused, wrong)
from cosim.master.algorithms import ALGORITHM_NAMES
from cosim.platform.did_you_mean import did_you_mean
from cosim.sweep.expressions import ExpressionError, parse_expression
from cosim.sweep.metrics import METRICS

STANDARD_LOOP = "standard_loop"
REQUIRED = ("name", "system", "simulation", "parameters", "metrics")
OBSERVE_DEFAULTS = {"response": "plant.q", "torque": "ctrl.tau", "actuator_torque": "plant.tau_act",
                    "velocity": "plant.qd"}
SPECIAL_PARAMETERS = ("controller", "step.target", "step.time")
MAX_RUNS = 10_000_000  # runs of one sweep file: the parameter columns (8 bytes a value) are built in the client
MAX_STEPS = 1_000_000  # macro steps of one run (1000 s at 1 ms): a sweep's runs are recorded whole in its worker


class SweepSpecError(ScenarioError):
    """A sweep file cannot be used; the message names the file and the key."""


def settle_of(data: dict) -> dict:
    """The `stable` criterion: band [fraction of the step] and window [s]; by default 5 % over the last second,
    or over the last fifth of runs shorter than 5 s."""
    window = min(1.0, 0.2 * data["simulation"]["stop_time"])
    return {"band": 0.05, "window": window, **(data.get("settle") or {})}


def _variable_name(name):
    component, dot, variable = name.partition(".") if isinstance(name, str) else ("", "", "")
    if not (dot and component and variable):
        raise refused(f"{name!r} is not of the form component.variable")
    return name


VariableName = Annotated[str, BeforeValidator(_variable_name)]
Positive = Annotated[Number, Field(gt=0)]
Count = Annotated[Integer, Field(ge=1, le=MAX_RUNS)]  # values or samples: checked before anything is built


class StepInput(Schema):
    """The step each run answers: on `input` (default ctrl.q_des) to `target` at `time` [s]."""

    input: VariableName = None
    target: Number = 1.0
    time: Annotated[Number, Field(ge=0)] = 0.0


class SweepSimulation(Schema):
    stop_time: Positive
    step: Positive
    algorithm: one_of(ALGORITHM_NAMES) = "gauss-seidel"

    @model_validator(mode="after")
    def _whole_bounded_steps(self):
        stop, h = self.stop_time, self.step
        if abs(round(stop / h) - stop / h) > 1e-9 * max(1.0, stop / h):
            raise refused(f"{h!r} s does not divide simulation.stop_time = {stop!r} s", key="step")
        if round(stop / h) > MAX_STEPS:
            raise refused(f"{stop!r} s at a step of {h!r} s is {round(stop / h)} macro steps per run; at most "
                          f"{MAX_STEPS} (a sweep's runs are recorded whole: shorten the runs or lengthen the step)",
                          key="stop_time")
        return self


class Settle(Schema):
    band: Positive = 0.05
    window: Positive = None


class Observe(Schema):
    response: VariableName = None
    torque: VariableName = None
    actuator_torque: VariableName = None
    velocity: VariableName = None


# ---- parameters: an axis of a grid or zip is a list, {values: [...], scale}, or {linspace|logspace: ..., scale}

Presets = Annotated[list[Text], Field(min_length=1)]    # the controller axis: names under controllers
Numbers = Annotated[list[Number], Field(min_length=1)]


def _list_kind(values) -> str:
    return "<presets>" if values and all(isinstance(v, str) for v in values) else "<numbers>"


AxisList = Annotated[Union[Annotated[Presets, Tag("<presets>")], Annotated[Numbers, Tag("<numbers>")]],
                     Discriminator(_list_kind)]


def _a_list(values):
    if not isinstance(values, list):
        _not_an_axis(values)
    return values


class ValuesAxis(Schema):
    values: Annotated[AxisList, BeforeValidator(_a_list)]
    scale: Number = 1.0


class Space(Schema):
    start: Number = Field(alias="from")
    end: Number = Field(alias="to")
    count: Count


class SpaceAxis(Schema):
    linspace: Space = None
    logspace: Space = None
    scale: Number = 1.0

    @model_validator(mode="before")
    @classmethod
    def _one_space(cls, data):
        if isinstance(data, dict) and sum(k in data for k in ("linspace", "logspace")) != 1:
            raise refused("needs exactly one of linspace, logspace")
        return data

    @model_validator(mode="after")
    def _positive_logspace(self):
        if self.logspace is not None and (self.logspace.start <= 0 or self.logspace.end <= 0):
            raise refused(f"logspace needs from and to > 0, found {self.logspace.start!r}, {self.logspace.end!r}",
                          key="logspace.from")
        return self

    def length(self) -> int:
        return (self.linspace or self.logspace).count


def _not_an_axis(axis):
    raise refused("must be a list, {values: [...]}, {linspace: {from, to, count}} or {logspace: ...}, found "
                  f"{axis!r}")


def _axis_kind(axis):
    if isinstance(axis, list):
        return _list_kind(axis)
    return "<values>" if "values" in axis else "<space>"


Axis = Annotated[Union[Annotated[Presets, Tag("<presets>")], Annotated[Numbers, Tag("<numbers>")],
                       Annotated[ValuesAxis, Tag("<values>")], Annotated[SpaceAxis, Tag("<space>")]],
                 Discriminator(_axis_kind),
                 BeforeValidator(lambda axis: _a_list(axis) if not isinstance(axis, dict) else axis)]


def _axis_values(axis):
    """The list of an axis given as a list or {values: [...]}, None for a linspace or logspace."""
    return axis if isinstance(axis, list) else axis.values if isinstance(axis, ValuesAxis) else None


def _axis_length(axis) -> int:
    values = _axis_values(axis)
    return len(values) if values is not None else axis.length()


def _ordered_pair(pair):
    if pair[1] <= pair[0]:
        raise refused(f"high must be above low, found {pair!r}")
    return pair


class RangeSpec(Schema):
    start: Number = Field(alias="from")
    end: Number = Field(alias="to")
    log: Flag = False

    @model_validator(mode="after")
    def _ordered(self):
        if self.end <= self.start:
            raise refused(f"high must be above low, found {{'from': {self.start!r}, 'to': {self.end!r}}}")
        if self.log and self.start <= 0:
            raise refused(f"a log range needs low > 0, found {self.start!r}")
        return self


def _range_kind(r):
    return "<pair>" if isinstance(r, list) else "<mapping>"


def _a_range(r):
    if not (isinstance(r, dict) or (isinstance(r, list) and len(r) == 2)):
        raise refused(f"must be [low, high] or {{from, to, log}}, found {r!r}")
    return r


Range = Annotated[Union[Annotated[Annotated[list[Number], AfterValidator(_ordered_pair)], Tag("<pair>")],
                        Annotated[RangeSpec, Tag("<mapping>")]],
                  Discriminator(_range_kind), BeforeValidator(_a_range)]


class Sampling(Schema):
    """`count` samples of the ranges (random: uniform; lhs: one per stratum), repeatable with `seed`."""

    count: Count
    seed: Annotated[Integer, Field(ge=0)] = 0
    ranges: Annotated[dict[str, Range], Field(min_length=1)]


class Parameters(Schema):
    grid: dict[str, Axis] = None
    zip: dict[str, Axis] = None
    random: Sampling = None
    lhs: Sampling = None

    @model_validator(mode="before")
    @classmethod
    def _something_varies(cls, data):
        if isinstance(data, dict) and not data:
            raise refused("needs at least one of grid, zip, random, lhs")
        return data

    @model_validator(mode="after")
    def _names_and_sizes(self):
        seen: set[str] = set()
        blocks: dict[str, int] = {}  # where: runs it contributes (the sweep is their product)

        def name_ok(name: str, key: str) -> None:
            if name in seen:
                raise refused("is varied twice", key=key)
            seen.add(name)
            if name not in SPECIAL_PARAMETERS:
                _named(name, key)

        for group in ("grid", "zip"):
            lengths = {}
            for name, axis in (getattr(self, group) or {}).items():
                name_ok(name, f"{group}.{name}")
                values = _axis_values(axis)
                where = f"{group}.{name}" if isinstance(axis, list) else f"{group}.{name}.values"
                for i, value in enumerate(values if name != "controller" and values is not None else ()):
                    if not finite(value):  # presets where numbers belong
                        raise wrong("a finite number", value, key=f"{where}[{i}]")
                lengths[name] = _axis_length(axis)
                if group == "grid":
                    blocks[f"parameters.grid.{name}"] = lengths[name]
            if group == "zip" and len(set(lengths.values())) > 1:
                raise refused(f"zipped lists must have one length, found {lengths}", key="zip")
            if group == "zip" and lengths:
                blocks["parameters.zip"] = next(iter(lengths.values()))
        for method in ("random", "lhs"):
            spec = getattr(self, method)
            if spec is None:
                continue
            blocks[f"parameters.{method}.count"] = spec.count
            for name in spec.ranges:
                key = f"{method}.ranges.{name}"
                name_ok(name, key)
                if name == "controller":
                    raise refused("a controller preset is chosen from a list (grid or zip), not sampled", key=key)
        total = math.prod(blocks.values())
        if total > MAX_RUNS:
            sizes = " x ".join(f"{n} ({key})" for key, n in blocks.items())
            raise refused(f"{sizes} = {total} runs; at most {MAX_RUNS} in one sweep file (split it into several)")
        return self


def _named(name: str, key: str) -> None:
    component, dot, variable = name.partition(".")
    if not (dot and component and variable):
        raise refused(f"{name!r} is not of the form component.variable", key=key)


# ---- metrics, expressions, figure

def _metric(name):
    if not isinstance(name, str) or name not in METRICS:
        hint = did_you_mean(name, sorted(METRICS), n=1) or f"; allowed: {', '.join(sorted(METRICS))}"
        raise refused(f"{name!r} is not a known metric{hint}")
    return name


def _listed_once(metrics):
    first: dict = {}  # name -> its first place: linear in the list's length
    for i, name in enumerate(metrics):
        if name in first:
            raise refused(f"{name!r} is listed twice (metrics[{first[name]}])", key=f"[{i}]")
        first.setdefault(name, i)
    return metrics


def _expression(text):
    if not isinstance(text, str):
        raise wrong("an expression as text", text)
    try:
        parse_expression(text)
    except ExpressionError as error:
        raise refused(str(error)) from None
    return text


def _new_names(expressions):
    for name in expressions:
        if name in METRICS:
            raise refused("is a metric's name; an expression needs a new one", key=name)
        if not name.isidentifier():
            raise refused("must be an identifier (letters, digits and _, not starting with a digit)", key=name)
    return expressions


class FigureAxis(Schema):
    parameter: Text
    label: Text = ""
    scale: Positive = 1.0
    log: Flag = False


class Figure(Schema):
    """A map of the metric `color` over the x and y grid parameters (membership: checked in plan.py)."""

    x: FigureAxis
    y: FigureAxis
    operating_point: dict[str, Number] = None
    color: Text = "overshoot_pct"

    @model_validator(mode="after")
    def _point_on_the_axes(self):
        for name in self.operating_point or {}:
            if name not in (self.x.parameter, self.y.parameter):
                raise refused("must be the x or the y parameter", key=f"operating_point.{name}")
        return self


def _system_text(system):
    if not isinstance(system, str):
        raise wrong(f"{STANDARD_LOOP!r} or the path of an .ssp file", system)
    return system


class SweepFile(Schema):
    MISSING: ClassVar[str] = f"a sweep scenario needs the keys {list(REQUIRED)}; missing {{key}}"
    kind: Literal["sweep"]
    name: Text
    description: Text = None
    system: Annotated[str, BeforeValidator(_system_text)]
    fmus: one_of(("auto", "native", "python"), "auto (native C FMUs when gcc builds them), native or python") = "auto"
    start_values: dict[str, StartValues] = None
    controllers: dict[str, StartValues] = None
    step: StepInput = None
    simulation: SweepSimulation
    settle: Settle = None
    observe: Observe = None
    parameters: Parameters
    metrics: Annotated[list[Annotated[str, BeforeValidator(_metric)]], Field(min_length=1),
                       AfterValidator(_listed_once)]
    expressions: Annotated[dict[str, Annotated[str, BeforeValidator(_expression)]], AfterValidator(_new_names)] = None
    figure: Figure = None
    batch_size: Annotated[Integer, Field(ge=1)] = None
    retries: Annotated[Integer, Field(ge=0)] = None
    source: object = None  # the loader's note of the file it read

    @model_validator(mode="after")
    def _fits_the_run(self):
        stop = self.simulation.stop_time
        step = self.step or StepInput()
        if step.time >= stop:
            raise refused(f"must be before simulation.stop_time = {stop!r}, found {step.time!r}", key="step.time")
        window = self.settle.window if self.settle and self.settle.window is not None else min(1.0, 0.2 * stop)
        if window > stop:
            raise refused(f"must not exceed simulation.stop_time = {stop!r}, found {window!r}", key="settle.window")
        presets = sorted(self.controllers or {})
        for group in ("grid", "zip"):
            for name, axis in (getattr(self.parameters, group) or {}).items():
                if name != "controller":
                    continue
                values = _axis_values(axis)
                key = f"parameters.{group}.{name}"
                if not values or not all(isinstance(v, str) for v in values):
                    raise refused(f"must be a list of controller presets {presets}, found "
                                  f"{values if values is not None else describe(axis)}", key=key)
                for value in values:
                    if value not in presets:
                        raise refused(f"{value!r} is not a preset under controllers: {presets}", key=key)
        if self.figure is not None:
            grid = self.parameters.grid or {}
            for axis in ("x", "y"):
                parameter = getattr(self.figure, axis).parameter
                if parameter == "controller":
                    raise refused(f"must be a numeric grid parameter {sorted(set(grid) - {'controller'})}, found "
                                  f"{parameter!r}", key=f"figure.{axis}.parameter")
            color = self.figure.color
            if color not in self.metrics or "stable" not in self.metrics:
                raise refused(f"the figure needs the metrics stable and {color!r} in metrics", key="figure.color")
        return self


def check_sweep(data: dict, source: str) -> None:
    """Raise SweepSpecError (one line: file, key, value, what is allowed) on anything wrong in a sweep file."""
    validated(SweepFile, data, source, SweepSpecError)
    _check_system(data, source)


def _check_system(data: dict, source: str) -> None:
    """The system: the standard loop, or an .ssp file beside the sweep file (which brings its own FMUs)."""
    def fail(key: str, message: str):
        raise SweepSpecError(f"{source}: {key}: {message}")

    system = data["system"]
    if system == STANDARD_LOOP:
        return
    path = Path(source).parent / system
    if path.suffix.lower() != ".ssp":
        fail("system", f"{system!r}: must be {STANDARD_LOOP!r} or an .ssp file (relative to the sweep file)")
    if not path.is_file():
        fail("system", f"{system!r}: no such file ({path})")
    if data.get("controllers"):
        fail("controllers", f"presets need system: {STANDARD_LOOP} (they set the component ctrl)")
    if "fmus" in data:
        fail("fmus", f"chooses the standard loop's FMUs; an SSP brings its own (system: {system!r})")
