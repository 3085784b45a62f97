"""What cosim.checks adds to scenario files, checked when a scenario is loaded: the `expect:` blocks of every kind
and the keys of `kind: system` (an SSP whose step response is measured)."""
from __future__ import annotations

import math
from pathlib import Path

from cosim.errors import ScenarioError
from cosim.experiments.loader import ScenarioKind, register_file_check, register_kind
from cosim.experiments.validation import check_scenario
from cosim.checks.spec import _suggest, read_expectations

SYSTEM_KEYS = ("name", "kind", "description", "ssp", "set", "signals", "simulation", "response", "expect")
RESPONSE_KEYS = ("variable", "target", "torque")


def _system(data: dict, source: str) -> None:
    def fail(key: str, message: str):
        raise ScenarioError(f"{source}: {key}: {message}")

    for key in data:
        if key not in SYSTEM_KEYS:
            fail(key, f"is not a key of a system scenario{_suggest(key, SYSTEM_KEYS)}; allowed: {list(SYSTEM_KEYS)}")
    if not isinstance(data["ssp"], str) or not data["ssp"]:
        fail("ssp", f"must be the path of an .ssp file (relative to this file), found {data['ssp']!r}")
    folder = Path(source).resolve().parent
    ssp = folder / data["ssp"]
    if not ssp.resolve().is_relative_to(folder):  # a scenario from elsewhere reads nothing outside its folder
        fail("ssp", f"{data['ssp']!r} leads outside the scenario's folder {folder}; only SSP files in that folder "
                    "or below are read")
    if not ssp.is_file():
        fail("ssp", f"{data['ssp']!r}: no such file ({ssp})")
    response = data["response"]
    if not isinstance(response, dict):
        fail("response", f"must be a mapping with variable and target, found {response!r}")
    for key in response:
        if key not in RESPONSE_KEYS:
            fail(f"response.{key}", f"is not a response key{_suggest(key, RESPONSE_KEYS)}; allowed: "
                                    f"{list(RESPONSE_KEYS)}")
    for key in ("variable", "torque"):
        value = response.get(key)
        if (key == "variable" or value is not None) and not (isinstance(value, str) and "." in value):
            fail(f"response.{key}", f"must be a variable named component.variable, found {value!r}")
    target = response.get("target")
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not math.isfinite(target) or target == 0:
        fail("response.target", f"must be a finite non-zero number (the step size from 0), found {target!r}")
    for key in ("set", "signals"):
        if not isinstance(data.get(key, {}), dict):
            fail(key, f"must be a mapping of component.variable names, found {data[key]!r}")
    for name, value in data.get("set", {}).items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or "." not in str(name):
            fail(f"set.{name}", f"must map component.variable to a number, found {value!r}")
    for name, spec in data.get("signals", {}).items():
        from cosim.master.signals import signal_from_dict

        try:
            signal_from_dict(spec) if not (isinstance(spec, dict) and "csv" in spec) else None
        except (TypeError, ValueError) as error:
            fail(f"signals.{name}", str(error))


def _check_system(data: dict, source: str) -> None:
    check_scenario(data, source)
    _system(data, source)


# an SSP with a step response to check; the `expect:` blocks of every scenario file but sweeps (theirs: sweep.spec)
register_kind("system", ScenarioKind(("name", "ssp", "simulation", "response"), _check_system))
register_file_check(read_expectations)
