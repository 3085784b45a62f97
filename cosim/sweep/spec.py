"""Read and check a `kind: sweep` scenario file: every key known (did-you-mean on typos), every value of the
right type and range, one line naming the file and the key before any run starts."""
from __future__ import annotations

import difflib
import math
from pathlib import Path

from cosim.master.algorithms import ALGORITHMS
from cosim.errors import ScenarioError
from cosim.sweep.expressions import ExpressionError, parse_expression
from cosim.sweep.metrics import METRICS

STANDARD_LOOP = "standard_loop"
TOP_KEYS = {"kind", "name", "description", "system", "start_values", "controllers", "step", "simulation",
            "parameters", "metrics", "expressions", "observe", "settle", "batch_size", "retries", "figure", "fmus"}
REQUIRED = ("name", "system", "simulation", "parameters", "metrics")
OBSERVE_DEFAULTS = {"response": "plant.q", "torque": "ctrl.tau", "actuator_torque": "plant.tau_act",
                    "velocity": "plant.qd"}
SPECIAL_PARAMETERS = ("controller", "step.target", "step.time")
MAX_RUNS = 10_000_000  # runs of one sweep file: the parameter columns (8 bytes a value) are built in the client
MAX_STEPS = 1_000_000  # macro steps of one run (1000 s at 1 ms): a sweep's runs are recorded whole in its worker


class SweepSpecError(ScenarioError):
    """A sweep file cannot be used; the message names the file and the key."""


class _Check:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, message: str):
        raise SweepSpecError(f"{self.source}: {key}: {message}")

    def keys(self, data: dict, allowed, where: str) -> None:
        for key in data:
            if key not in allowed:
                near = difflib.get_close_matches(str(key), sorted(allowed), n=1)
                hint = f"; did you mean {near[0]!r}?" if near else f"; allowed: {', '.join(sorted(allowed))}"
                self.fail(f"{where}{key}", f"is not a known key{hint}")

    def mapping(self, data: dict, key: str, where: str = "", required: bool = False) -> dict:
        if key not in data and not required:
            return {}
        value = data.get(key)
        if not isinstance(value, dict):
            self.fail(f"{where}{key}", f"must be a mapping, found {value!r}")
        return value

    def number(self, value, key: str, positive: bool = False, minimum: float | None = None,
               integer: bool = False):
        kind = int if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kind) or not math.isfinite(value):
            self.fail(key, f"must be a finite {'integer' if integer else 'number'}, found {value!r}")
        if positive and value <= 0:
            self.fail(key, f"must be > 0, found {value!r}")
        if minimum is not None and value < minimum:
            self.fail(key, f"must be >= {minimum:g}, found {value!r}")
        return value

    def variable_name(self, name, key: str) -> None:
        component, dot, variable = str(name).partition(".")
        if not (isinstance(name, str) and dot and component and variable):
            self.fail(key, f"{name!r} is not of the form component.variable")


def settle_of(data: dict) -> dict:
    """The `stable` criterion: band [fraction of the step] and window [s]; by default 5 % over the last second,
    or over the last fifth of runs shorter than 5 s."""
    window = min(1.0, 0.2 * data["simulation"]["stop_time"])
    return {"band": 0.05, "window": window, **(data.get("settle") or {})}


def check_sweep(data: dict, source: str) -> None:
    """Raise SweepSpecError (one line: file, key, value, what is allowed) on anything wrong in a sweep file."""
    c = _Check(source)
    c.keys(data, TOP_KEYS | {"source"}, "")
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        c.fail(missing[0], f"a sweep scenario needs the keys {list(REQUIRED)}; missing {missing}")
    if not isinstance(data["name"], str):
        c.fail("name", f"must be text, found {data['name']!r}")
    _check_system(c, data, source)
    controllers = c.mapping(data, "controllers")
    for name, values in controllers.items():
        _start_values(c, values, f"controllers.{name}")
    for component, values in c.mapping(data, "start_values").items():
        _start_values(c, values, f"start_values.{component}")
    step = c.mapping(data, "step")
    c.keys(step, {"input", "target", "time"}, "step.")
    if "input" in step:
        c.variable_name(step["input"], "step.input")
    c.number(step.get("target", 1.0), "step.target")
    c.number(step.get("time", 0.0), "step.time", minimum=0.0)
    sim = c.mapping(data, "simulation", required=True)
    c.keys(sim, {"stop_time", "step", "algorithm"}, "simulation.")
    stop = c.number(sim.get("stop_time"), "simulation.stop_time", positive=True)
    h = c.number(sim.get("step"), "simulation.step", positive=True)
    if abs(round(stop / h) - stop / h) > 1e-9 * max(1.0, stop / h):
        c.fail("simulation.step", f"{h!r} s does not divide simulation.stop_time = {stop!r} s")
    if round(stop / h) > MAX_STEPS:
        c.fail("simulation.stop_time", f"{stop!r} s at a step of {h!r} s is {round(stop / h)} macro steps per run; at "
               f"most {MAX_STEPS} (a sweep's runs are recorded whole: shorten the runs or lengthen the step)")
    if step.get("time", 0.0) >= stop:
        c.fail("step.time", f"must be before simulation.stop_time = {stop!r}, found {step['time']!r}")
    if sim.get("algorithm", "gauss-seidel") not in ALGORITHMS:
        c.fail("simulation.algorithm", f"must be one of {sorted(ALGORITHMS)}, found {sim.get('algorithm')!r}")
    settle = c.mapping(data, "settle")
    c.keys(settle, {"band", "window"}, "settle.")
    c.number(settle.get("band", 0.05), "settle.band", positive=True)
    window = c.number(settle_of(data)["window"], "settle.window", positive=True)
    if window > stop:
        c.fail("settle.window", f"must not exceed simulation.stop_time = {stop!r}, found {window!r}")
    observe = c.mapping(data, "observe")
    c.keys(observe, set(OBSERVE_DEFAULTS), "observe.")
    for key, name in observe.items():
        c.variable_name(name, f"observe.{key}")
    _check_parameters(c, c.mapping(data, "parameters", required=True), controllers)
    metrics = data["metrics"]
    if not isinstance(metrics, list) or not metrics:
        c.fail("metrics", f"must be a non-empty list of {sorted(METRICS)}, found {metrics!r}")
    for i, name in enumerate(metrics):
        if name in metrics[:i]:
            c.fail(f"metrics[{i}]", f"{name!r} is listed twice (metrics[{metrics.index(name)}])")
        if name not in METRICS:
            near = difflib.get_close_matches(str(name), sorted(METRICS), n=1)
            c.fail(f"metrics[{i}]", f"{name!r} is not a known metric" +
                   (f"; did you mean {near[0]!r}?" if near else f"; allowed: {', '.join(sorted(METRICS))}"))
    for name, text in c.mapping(data, "expressions").items():
        if name in METRICS or not str(name).isidentifier():
            c.fail(f"expressions.{name}", "must be a new identifier, not a metric's name")
        if not isinstance(text, str):
            c.fail(f"expressions.{name}", f"must be an expression as text, found {text!r}")
        try:
            parse_expression(text)
        except ExpressionError as error:
            c.fail(f"expressions.{name}", str(error))
    _check_figure(c, c.mapping(data, "figure"), data)
    if "batch_size" in data:
        c.number(data["batch_size"], "batch_size", integer=True, minimum=1)
    if "retries" in data:
        c.number(data["retries"], "retries", integer=True, minimum=0)


def _check_figure(c: _Check, figure: dict, data: dict) -> None:
    """figure: {x: {parameter, label, scale}, y: {...}, operating_point: {parameter: value}, color: metric}."""
    if not figure:
        return
    c.keys(figure, {"x", "y", "operating_point", "color"}, "figure.")
    grid = data["parameters"].get("grid", {}) if isinstance(data["parameters"], dict) else {}
    for axis in ("x", "y"):
        spec = c.mapping(figure, axis, "figure.", required=True)
        c.keys(spec, {"parameter", "label", "scale", "log"}, f"figure.{axis}.")
        if not isinstance(spec.get("log", False), bool):
            c.fail(f"figure.{axis}.log", f"must be true or false, found {spec['log']!r}")
        # membership in the grid is checked with the FMUs (plan.py), after the grid's names get their did-you-mean
        if not isinstance(spec.get("parameter"), str) or spec.get("parameter") == "controller":
            c.fail(f"figure.{axis}.parameter", f"must be a numeric grid parameter {sorted(set(grid) - {'controller'})}"
                   f", found {spec.get('parameter')!r}")
        if "scale" in spec:
            c.number(spec["scale"], f"figure.{axis}.scale", positive=True)
        if not isinstance(spec.get("label", ""), str):
            c.fail(f"figure.{axis}.label", f"must be text, found {spec['label']!r}")
    for name, value in c.mapping(figure, "operating_point", "figure.").items():
        if name not in (figure["x"]["parameter"], figure["y"]["parameter"]):
            c.fail(f"figure.operating_point.{name}", "must be the x or the y parameter")
        c.number(value, f"figure.operating_point.{name}")
    color = figure.get("color", "overshoot_pct")
    if color not in data["metrics"] or "stable" not in data["metrics"]:
        c.fail("figure.color", f"the figure needs the metrics stable and {color!r} in metrics")


def _check_system(c: _Check, data: dict, source: str) -> None:
    system = data["system"]
    if not isinstance(system, str):
        c.fail("system", f"must be {STANDARD_LOOP!r} or the path of an .ssp file, found {system!r}")
    if system == STANDARD_LOOP:
        if data.get("fmus", "auto") not in ("auto", "native", "python"):
            c.fail("fmus", f"must be auto (native C FMUs when gcc builds them), native or python, found "
                   f"{data['fmus']!r}")
        return
    path = Path(source).parent / system
    if path.suffix.lower() != ".ssp":
        c.fail("system", f"{system!r}: must be {STANDARD_LOOP!r} or an .ssp file (relative to the sweep file)")
    if not path.is_file():
        c.fail("system", f"{system!r}: no such file ({path})")
    if data.get("controllers"):
        c.fail("controllers", f"presets need system: {STANDARD_LOOP} (they set the component ctrl)")
    if "fmus" in data:
        c.fail("fmus", f"chooses the standard loop's FMUs; an SSP brings its own (system: {system!r})")


def _start_values(c: _Check, values, where: str) -> None:
    if not isinstance(values, dict):
        c.fail(where, f"must be a mapping of variable: number, found {values!r}")
    for key, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            c.fail(f"{where}.{key}", f"must be a finite number, found {value!r}")


def _check_parameters(c: _Check, parameters: dict, controllers: dict) -> None:
    c.keys(parameters, {"grid", "zip", "random", "lhs"}, "parameters.")
    if not parameters:
        c.fail("parameters", "needs at least one of grid, zip, random, lhs")
    seen: set[str] = set()
    blocks: dict[str, int] = {}  # where: runs it contributes (the sweep is their product)

    def name_ok(name, key: str) -> None:
        if name in seen:
            c.fail(key, "is varied twice")
        seen.add(name)
        if name not in SPECIAL_PARAMETERS:
            c.variable_name(name, key)

    for group in ("grid", "zip"):
        lengths = {}
        for name, axis in c.mapping(parameters, group, "parameters.").items():
            key = f"parameters.{group}.{name}"
            name_ok(name, key)
            lengths[name] = _axis(c, axis, key, name, controllers)
            if group == "grid":
                blocks[key] = lengths[name]
        if group == "zip" and len(set(lengths.values())) > 1:
            c.fail("parameters.zip", f"zipped lists must have one length, found {lengths}")
        if group == "zip" and lengths:
            blocks["parameters.zip"] = next(iter(lengths.values()))
    for method in ("random", "lhs"):
        if method not in parameters:
            continue
        spec, where = c.mapping(parameters, method, "parameters."), f"parameters.{method}."
        c.keys(spec, {"count", "seed", "ranges"}, where)
        blocks[f"{where}count"] = _count(c, spec.get("count"), f"{where}count")
        c.number(spec.get("seed", 0), f"{where}seed", integer=True, minimum=0)
        ranges = c.mapping(spec, "ranges", where, required=True)
        if not ranges:
            c.fail(f"{where}ranges", "needs at least one parameter: [low, high]")
        for name, r in ranges.items():
            key = f"{where}ranges.{name}"
            name_ok(name, key)
            if name == "controller":
                c.fail(key, "a controller preset is chosen from a list (grid or zip), not sampled")
            if isinstance(r, dict):
                c.keys(r, {"from", "to", "log"}, f"{key}.")
                low, high, log = r.get("from"), r.get("to"), r.get("log", False)
                if not isinstance(log, bool):
                    c.fail(f"{key}.log", f"must be true or false, found {log!r}")
            elif isinstance(r, list) and len(r) == 2:
                (low, high), log = r, False
            else:
                c.fail(key, f"must be [low, high] or {{from, to, log}}, found {r!r}")
            c.number(low, f"{key} low")
            if c.number(high, f"{key} high") <= low:
                c.fail(key, f"high must be above low, found {r!r}")
            if log and low <= 0:
                c.fail(key, f"a log range needs low > 0, found {low!r}")
    total = math.prod(blocks.values())
    if total > MAX_RUNS:
        sizes = " x ".join(f"{n} ({key})" for key, n in blocks.items())
        c.fail("parameters", f"{sizes} = {total} runs; at most {MAX_RUNS} in one sweep file (split it into several)")


def _count(c: _Check, value, key: str) -> int:
    """A number of values or samples: an integer from 1 to MAX_RUNS (checked before anything is built)."""
    c.number(value, key, integer=True, minimum=1)
    if value > MAX_RUNS:
        c.fail(key, f"must be at most {MAX_RUNS} (runs of one sweep file), found {value!r}")
    return value


def _axis(c: _Check, axis, key: str, name: str, controllers: dict) -> int:
    """Check one grid or zip axis; returns its number of values (without building linspace/logspace)."""
    if name == "controller":
        if not isinstance(axis, list) or not axis:
            c.fail(key, f"must be a list of controller presets {sorted(controllers)}, found {axis!r}")
        for value in axis:
            if value not in controllers:
                c.fail(key, f"{value!r} is not a preset under controllers: {sorted(controllers)}")
        return len(axis)
    if isinstance(axis, dict) and "values" in axis:
        c.keys(axis, {"values", "scale"}, f"{key}.")
        length = _axis(c, axis["values"], f"{key}.values", name, controllers)
        if "scale" in axis:
            c.number(axis["scale"], f"{key}.scale")
        return length
    if isinstance(axis, list):
        if not axis:
            c.fail(key, "must not be empty")
        for i, value in enumerate(axis):
            c.number(value, f"{key}[{i}]")
        return len(axis)
    if not isinstance(axis, dict):
        c.fail(key, f"must be a list, {{values: [...]}}, {{linspace: {{from, to, count}}}} or {{logspace: ...}}, "
                    f"found {axis!r}")
    c.keys(axis, {"values", "linspace", "logspace", "scale"}, f"{key}.")
    spaces = [k for k in ("linspace", "logspace") if k in axis]
    if len(spaces) != 1:
        c.fail(key, "needs exactly one of linspace, logspace")
    space = c.mapping(axis, spaces[0], f"{key}.")
    where = f"{key}.{spaces[0]}."
    c.keys(space, {"from", "to", "count"}, where)
    low, high = c.number(space.get("from"), f"{where}from"), c.number(space.get("to"), f"{where}to")
    count = _count(c, space.get("count"), f"{where}count")
    if spaces[0] == "logspace" and (low <= 0 or high <= 0):
        c.fail(f"{where}from", f"logspace needs from and to > 0, found {low!r}, {high!r}")
    if "scale" in axis:
        c.number(axis["scale"], f"{key}.scale")
    return count
