"""A scenario's FMU start values (controller and plant mappings, per case, per setting) checked before its first
run: against the FMUs' model descriptions (known variables with close candidates, parameters or unconnected
inputs, whole 32-bit numbers for Integers: `law: 2.5`, `seed: 1.5`, declared min/max), then by the FMU itself in
a dry initialization of each mapping (`beta: 1.0` is inside the declared 0..1 but the controller needs beta < 1)."""
from __future__ import annotations

from cosim.master.fmi.variable_types import array_problem, scalar_names
from cosim.master.dry_run import InitializationRefused, dry_initialize
from cosim.master.start_values import StartValueError, coerce_start_value, fmu_variables
from cosim.platform.did_you_mean import did_you_mean
from cosim.master.system import Component, System
from cosim.errors import ScenarioError

# kind -> (key path, role); '*' is every entry of a list or mapping; keys that are not FMU variables are skipped
MAPPINGS = {
    "step": (("controller", "controller"), ("plant", "plant"), ("cases.*.pd", "controller"),
             ("cases.*.phd", "controller")),
    "stability": (("controller", "controller"), ("plant", "plant"), ("controllers.*", "controller")),
    "frequency": (("controller", "controller"), ("torque_input.ideal_plant", "plant"),
                  ("torque_input.hardware_plant", "plant"), ("torque_input.hardware_controller", "controller")),
    "hysteresis": (("settings.*", "controller"),),
}
# what the runner adds to a mapping: the law of a PD / PHD case or a hysteresis setting
IMPLIED = {"cases.*.pd": {"law": 2}, "cases.*.phd": {"law": 1}, "settings.*": {"law": 1}}
BASE = {"controller": "controller", "plant": "plant"}  # the scenario's common mapping for each role
NOT_VARIABLES = {"match_pd", "name"}
# start values the runners set from other keys: a value here would be silently replaced
RUNNER_SETS = {"step": {"controller": {"q_des": "from target"}, "plant": {"J": "from inertias"}},
               "stability": {"controller": {"q_des": "from target"}, "plant": {"J": "from inertia"}},
               "frequency": {"controller": {}, "plant": {"J": "from inertia"}},
               "hysteresis": {"controller": {}, "plant": {}}}  # scenario keys that sit beside the start values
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
                problem = array_problem(role, name, variables[role])
                if problem:
                    raise ScenarioError(f"{key}: {problem}")
                if name not in variables[role]:
                    raise ScenarioError(f"{key}: the {role} FMU has no variable {name!r}"
                                        + did_you_mean(name, scalar_names(variables[role])))
                runner_sets = RUNNER_SETS[scenario["kind"]][role]
                if name in runner_sets:
                    raise ScenarioError(f"{key}: the scenario sets {name} itself ({runner_sets[name]}); remove it "
                                        "here")
                if name in CONNECTED[role]:
                    raise ScenarioError(f"{key}: {name} is an input the closed loop connects; it takes no start "
                                        "value")
                try:
                    coerce_start_value("ctrl" if role == "controller" else "plant", variables[role][name], value)
                except StartValueError as error:
                    raise ScenarioError(f"{key}: {error}") from None
            base = scenario.get(BASE[role], {}) if path != BASE[role] and scenario["kind"] != "frequency" else {}
            values = {**(base if isinstance(base, dict) else {}), **IMPLIED.get(path, {}),
                      **{k: v for k, v in mapping.items() if k not in NOT_VARIABLES}}
            try:
                dry_initialize(System(components=(Component("ctrl" if role == "controller" else "plant",
                                                            fmus[role], values),)))
            except InitializationRefused as error:
                raise ScenarioError(f"{scenario['source']}: {where}: {error}") from None
