"""Type and range checks of scenario files, so that a bad value is refused by file and key before any run."""
from __future__ import annotations

import math

from ..algorithms import ALGORITHMS


class ScenarioError(ValueError):
    """A scenario file cannot be used; the message names the file and the key."""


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
        return value


def check_scenario(data: dict, source: str) -> None:
    c = _Checker(source)
    kind = data["kind"]
    if "simulation" in data:
        sim = c.mapping(data, "simulation")
        c.number(sim, "step", "simulation.", positive=True)
        c.number(sim, "stop_time", "simulation.", positive=True)
        if sim.get("algorithm", "gauss-seidel") not in ALGORITHMS:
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
            pd, phd = c.mapping(case, "pd"), c.mapping(case, "phd")
            c.number(pd, "k", f"cases[{i}].pd.", positive=True)
            c.number(pd, "b", f"cases[{i}].pd.", positive=True)
            c.numbers(pd, f"cases[{i}].pd.")
            if not phd.get("match_pd"):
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
            c.numbers(c.mapping(data["controllers"], name), f"controllers.{name}.")
        for key in ("bandwidth_hz", "delay_s"):
            search = c.mapping(data, key)
            low = c.number(search, "low", f"{key}.", minimum=0.0)
            if c.number(search, "high", f"{key}.", positive=True) <= low:
                c.fail(f"{key}.high", "must be above low")
            c.number(search, "iterations", f"{key}.", integer=True, minimum=1)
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
        c.number(omegas, "count", "position_input.omegas.", integer=True, minimum=1)
        c.number(pos, "samples_per_period", "position_input.", integer=True, minimum=8)
        c.number(pos, "periods", "position_input.", integer=True, minimum=1)
        tor = c.mapping(data, "torque_input")
        for key in ("amplitude", "omega0", "omega1", "duration", "step"):
            c.number(tor, key, "torque_input.", positive=True)
        c.number(tor, "nperseg", "torque_input.", integer=True, minimum=16)
        band = c.mapping(tor, "band")
        c.number(band, "from", "torque_input.band.", positive=True)
        c.number(band, "to", "torque_input.band.", positive=True)
        for key in ("ideal_plant", "hardware_plant", "hardware_controller"):
            c.numbers(c.mapping(tor, key), f"torque_input.{key}.")
    elif kind == "hysteresis":
        c.number(data, "amplitude", "", positive=True)
        c.number(data, "omega", "", positive=True)
        c.number(data, "samples_per_period", "", integer=True, minimum=8)
        for i, setting in enumerate(c.items(data, "settings")):
            if not isinstance(setting, dict) or not isinstance(setting.get("name"), str):
                c.fail(f"settings[{i}]", "must be a mapping with a name")
            c.numbers({k: v for k, v in setting.items() if k != "name"}, f"settings[{i}].")
