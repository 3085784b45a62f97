"""A scenario's FMU start values (controller and plant mappings, per case, per setting) checked against the FMUs'
model descriptions before its first run: known variables (with close candidates), parameters or unconnected
inputs, whole 32-bit numbers for Integers (`law: 2.5`, `seed: 1.5`), declared min/max."""
from __future__ import annotations

from ..start_values import StartValueError, coerce_start_value, did_you_mean, fmu_variables
from .validation import ScenarioError

# kind -> (key path, role); '*' is every entry of a list or mapping; keys that are not FMU variables are skipped
MAPPINGS = {
    "step": (("controller", "controller"), ("plant", "plant"), ("cases.*.pd", "controller"),
             ("cases.*.phd", "controller")),
    "stability": (("controller", "controller"), ("plant", "plant"), ("controllers.*", "controller")),
    "frequency": (("controller", "controller"), ("torque_input.ideal_plant", "plant"),
                  ("torque_input.hardware_plant", "plant"), ("torque_input.hardware_controller", "controller")),
    "hysteresis": (("settings.*", "controller"),),
}
NOT_VARIABLES = {"match_pd", "name"}  # scenario keys that sit beside the start values
# inputs the standard loop connects: the scenario cannot give them start values
CONNECTED = {"controller": {"q", "qd"}, "plant": {"tau_cmd"}}


def _mappings(data, path: list[str], where: str):
    if not path:
        yield where, data
        return
    key, rest = path[0], path[1:]
    if key == "*":
        items = enumerate(data) if isinstance(data, list) else data.items() if isinstance(data, dict) else ()
        for index, value in items:
            label = f"{where}[{index}]" if isinstance(data, list) else f"{where}.{index}"
            yield from _mappings(value, rest, label)
    elif isinstance(data, dict) and key in data:
        yield from _mappings(data[key], rest, f"{where}.{key}" if where else key)


def check_scenario_start_values(scenario: dict, fmus: dict) -> None:
    """ScenarioError naming the file and the key path for the first start value its FMU would not take."""
    variables = {role: fmu_variables(path) for role, path in fmus.items()}
    for path, role in MAPPINGS.get(scenario["kind"], ()):
        for where, mapping in _mappings(scenario, path.split("."), ""):
            if not isinstance(mapping, dict):
                continue
            for name, value in mapping.items():
                if name in NOT_VARIABLES:
                    continue
                key = f"{scenario['source']}: {where}.{name}"
                if name not in variables[role]:
                    raise ScenarioError(f"{key}: the {role} FMU has no variable {name!r}"
                                        + did_you_mean(name, variables[role]))
                if name in CONNECTED[role]:
                    raise ScenarioError(f"{key}: {name} is an input the closed loop connects; it takes no start "
                                        "value")
                try:
                    coerce_start_value("ctrl" if role == "controller" else "plant", variables[role][name], value)
                except StartValueError as error:
                    raise ScenarioError(f"{key}: {error}") from None
