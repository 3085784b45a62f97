"""Type and range checks of scenario files, so that a bad value is refused by file and key before any run."""
from __future__ import annotations

import difflib
import math

from cosim.errors import ScenarioError
from cosim.master.algorithms import ALGORITHMS


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, message: str):
        raise ScenarioError(f"{self.source}: {key}: {message}")

    def mapping(self, data, key: str) -> dict:
        value = data.get(key, {}) if isinstance(data, dict) else None
        if not isinstance(value, dict):
            self.fail(key, f"must be a mapping, found {type(value).__name__}")
        return value

    def number(self, data: dict, key: str, where: str, positive: bool = False, integer: bool = False,
               minimum: float | None = None):
        value = data.get(key)
        kind = int if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kind) or not math.isfinite(value):
            self.fail(f"{where}{key}", f"must be a finite {'integer' if integer else 'number'}, found {value!r}")
        if positive and value <= 0:
            self.fail(f"{where}{key}", f"must be > 0, found {value!r}")
        if minimum is not None and value < minimum:
            self.fail(f"{where}{key}", f"must be >= {minimum}, found {value!r}")
        return value

    def numbers(self, data: dict, where: str) -> None:
        """Every value of a start-value mapping (controller, plant) is a number."""
        for key, value in data.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.fail(f"{where}{key}", f"must be a number, found {value!r}")

    def items(self, data: dict, key: str) -> list:
        value = data.get(key)
        if not isinstance(value, list) or not value:
            self.fail(key, f"must be a non-empty list, found {value!r}")
        if len(value) > MAX_COUNT:
            self.fail(key, f"has {len(value)} entries; at most {MAX_COUNT}")
        return value


ANY = None  # a mapping of FMU start values: its keys are checked against the FMU (scenarios/start_values.py)
SIMULATION = {"step": None, "stop_time": None, "algorithm": None}
COMMON = {"name": None, "kind": None, "description": None, "expect": ANY}  # expect: checked by cosim.checks
KEYS = {
    "step": {**COMMON, "nominal_inertia": None, "inertias": None, "target": None, "simulation": SIMULATION,
             "plant": ANY, "controller": ANY,
             "cases": [{"name": None, "pd": ANY, "phd": ANY, "printed": {"k": None, "beta": None}, "expect": ANY}]},
    "stability": {**COMMON, "inertia": None, "target": None, "simulation": SIMULATION,
                  "settle": {"band": None, "window": None}, "plant": ANY, "controller": ANY, "controllers": ANY,
                  "bandwidth_hz": {"low": None, "high": None, "iterations": None},
                  "delay_s": {"low": None, "high": None, "iterations": None}},
    "frequency": {**COMMON, "controller": ANY, "inertia": None,
                  "position_input": {"amplitude": None, "omegas": {"from": None, "to": None, "count": None},
                                     "samples_per_period": None, "periods": None},
                  "torque_input": {"amplitude": None, "omega0": None, "omega1": None, "duration": None, "step": None,
                                   "nperseg": None, "band": {"from": None, "to": None}, "ideal_plant": ANY,
                                   "hardware_plant": ANY, "hardware_controller": ANY}},
    "hysteresis": {**COMMON, "amplitude": None, "omega": None, "samples_per_period": None, "settings": ANY},
    "system": {**COMMON, "ssp": None, "set": ANY, "signals": ANY, "simulation": SIMULATION,  # cosim.checks
               "response": {"variable": None, "target": None, "torque": None}},
}
MAX_STEPS = 10_000_000     # macro steps of one run: its recorded rows must fit in memory
MAX_COUNT = 1000           # frequencies, inertias, cases, settings
MAX_ITERATIONS = 60        # bisection halvings (2**-60 of the bracket is below double precision)


def _check_keys(c: "_Checker", data, schema: dict, where: str) -> None:
    """Unknown keys anywhere in the scenario are refused with close candidates."""
    from cosim.formats.yaml_files import unknown_keys

    problem = unknown_keys(data, schema, where)
    if problem:
        raise ScenarioError(f"{c.source}: {problem}")
    for key, sub in schema.items():
        value = data.get(key)
        if isinstance(sub, dict) and isinstance(value, dict):
            _check_keys(c, value, sub, f"{where}{key}.")
        elif isinstance(sub, list) and isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, dict):
                    _check_keys(c, item, sub[0], f"{where}{key}[{i}].")


def _check_text(c: "_Checker", data: dict, key: str, where: str, required: bool = True) -> None:
    if key not in data and not required:
        return
    value = data.get(key)
    if not isinstance(value, str) or not value.strip():
        from cosim.formats.yaml_files import describe
        c.fail(f"{where}{key}", f"must be non-empty text, found {describe(value)}")


def _check_steps(c: "_Checker", duration: float, step: float, where: str) -> None:
    if duration / step > MAX_STEPS:
        c.fail(where, f"{duration!r} s / {step!r} s is {duration / step:.3g} steps; at most {MAX_STEPS:.0e} per run")


def check_scenario(data: dict, source: str) -> None:
    c = _Checker(source)
    kind = data["kind"]
    _check_keys(c, data, KEYS[kind], "")
    _check_text(c, data, "name", "")
    _check_text(c, data, "description", "", required=False)
    if "simulation" in data:
        sim = c.mapping(data, "simulation")
        c.number(sim, "step", "simulation.", positive=True)
        c.number(sim, "stop_time", "simulation.", positive=True)
        _check_steps(c, sim["stop_time"], sim["step"], "simulation")
        algorithm = sim.get("algorithm", "gauss-seidel")
        if not isinstance(algorithm, str) or algorithm not in ALGORITHMS:
            c.fail("simulation.algorithm", f"must be one of {sorted(ALGORITHMS)}, found {sim.get('algorithm')!r}")
    for key in ("plant", "controller"):
        if key in data and kind != "frequency":
            c.numbers(c.mapping(data, key), f"{key}.")
    if kind == "step":
        c.number(data, "target", "")
        c.number(data, "nominal_inertia", "", positive=True)
        for i, inertia in enumerate(c.items(data, "inertias")):
            c.number({"value": inertia}, "value", f"inertias[{i}].", positive=True)
        for i, case in enumerate(c.items(data, "cases")):
            if not isinstance(case, dict) or not isinstance(case.get("name"), str):
                c.fail(f"cases[{i}]", "must be a mapping with a name")
            _check_text(c, case, "name", f"cases[{i}].")
            phd = case.get("phd")
            if isinstance(phd, dict) and "match_pd" in phd and not isinstance(phd["match_pd"], bool):
                c.fail(f"cases[{i}].phd.match_pd", f"must be true or false, found {case['phd']['match_pd']!r}")
            if "printed" in case:
                printed = case["printed"]
                if not isinstance(printed, dict):
                    c.fail(f"cases[{i}].printed", f"must be a mapping like {{k: 1288.0, beta: 0.57}}, found "
                           f"{printed!r}")
                for key in printed:
                    c.number(printed, key, f"cases[{i}].printed.")
            pd, phd = c.mapping(case, "pd"), c.mapping(case, "phd")
            c.number(pd, "k", f"cases[{i}].pd.", positive=True)
            c.number(pd, "b", f"cases[{i}].pd.", positive=True)
            c.numbers(pd, f"cases[{i}].pd.")
            for key in phd:
                if key != "match_pd" and difflib.get_close_matches(str(key), ["match_pd"], cutoff=0.75):
                    c.fail(f"cases[{i}].phd.{key}", "unknown key; did you mean 'match_pd'?")
            if not phd.get("match_pd"):
                if "k" not in phd and "beta" not in phd:
                    c.fail(f"cases[{i}].phd", "needs k and beta, or match_pd: true to compute them (eqs. 12-13)")
                c.number(phd, "k", f"cases[{i}].phd.", positive=True)
                c.number(phd, "beta", f"cases[{i}].phd.")
            c.numbers({k: v for k, v in phd.items() if k != "match_pd"}, f"cases[{i}].phd.")
    elif kind == "stability":
        c.number(data, "target", "")
        c.number(data, "inertia", "", positive=True)
        settle = c.mapping(data, "settle")
        c.number(settle, "band", "settle.", positive=True)
        c.number(settle, "window", "settle.", positive=True)
        for name, params in c.mapping(data, "controllers").items():
            if not isinstance(name, str) or not name:
                c.fail("controllers", f"{name!r} is not a controller name (text)")
            c.numbers(c.mapping(data["controllers"], name), f"controllers.{name}.")
        for key in ("bandwidth_hz", "delay_s"):
            search = c.mapping(data, key)
            low = c.number(search, "low", f"{key}.", minimum=0.0)
            if c.number(search, "high", f"{key}.", positive=True) <= low:
                c.fail(f"{key}.high", "must be above low")
            if c.number(search, "iterations", f"{key}.", integer=True, minimum=1) > MAX_ITERATIONS:
                c.fail(f"{key}.iterations", f"must be at most {MAX_ITERATIONS}, found {search['iterations']!r}")
    elif kind == "frequency":
        controller = c.mapping(data, "controller")
        c.numbers(controller, "controller.")
        c.number(controller, "k", "controller.", positive=True)
        c.number(controller, "beta", "controller.")
        c.number(data, "inertia", "", positive=True)
        pos = c.mapping(data, "position_input")
        c.number(pos, "amplitude", "position_input.", positive=True)
        omegas = c.mapping(pos, "omegas")
        c.number(omegas, "from", "position_input.omegas.", positive=True)
        c.number(omegas, "to", "position_input.omegas.", positive=True)
        if c.number(omegas, "count", "position_input.omegas.", integer=True, minimum=1) > MAX_COUNT:
            c.fail("position_input.omegas.count", f"must be at most {MAX_COUNT}, found {omegas['count']!r}")
        c.number(pos, "samples_per_period", "position_input.", integer=True, minimum=8)
        c.number(pos, "periods", "position_input.", integer=True, minimum=1)
        if pos["samples_per_period"] * pos["periods"] > MAX_STEPS:
            c.fail("position_input.samples_per_period", f"{pos['samples_per_period']} samples x {pos['periods']} "
                   f"periods is more than {MAX_STEPS:.0e} steps per run")
        tor = c.mapping(data, "torque_input")
        for key in ("amplitude", "omega0", "omega1", "duration", "step"):
            c.number(tor, key, "torque_input.", positive=True)
        _check_steps(c, tor["duration"], tor["step"], "torque_input.duration")
        if c.number(tor, "nperseg", "torque_input.", integer=True, minimum=16) > tor["duration"] / tor["step"]:
            c.fail("torque_input.nperseg", f"{tor['nperseg']} is longer than the run's "
                   f"{tor['duration'] / tor['step']:.0f} samples")
        band = c.mapping(tor, "band")
        c.number(band, "from", "torque_input.band.", positive=True)
        c.number(band, "to", "torque_input.band.", positive=True)
        for key in ("ideal_plant", "hardware_plant", "hardware_controller"):
            c.numbers(c.mapping(tor, key), f"torque_input.{key}.")
    elif kind == "hysteresis":
        c.number(data, "amplitude", "", positive=True)
        c.number(data, "omega", "", positive=True)
        if c.number(data, "samples_per_period", "", integer=True, minimum=8) > MAX_STEPS:
            c.fail("samples_per_period", f"must be at most {MAX_STEPS:.0e}, found {data['samples_per_period']!r}")
        for i, setting in enumerate(c.items(data, "settings")):
            if not isinstance(setting, dict) or not isinstance(setting.get("name"), str):
                c.fail(f"settings[{i}]", "must be a mapping with a name")
            _check_text(c, setting, "name", f"settings[{i}].")
            c.numbers({k: v for k, v in setting.items() if k != "name"}, f"settings[{i}].")
