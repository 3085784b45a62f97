"""Read scenario files (YAML data in cosim/experiments/data, or any path) and check them by their kind.

Scenario kinds are a registry: this layer registers the paper's kinds (step, stability, frequency, hysteresis,
sweep); a layer above adds its own with `register_kind` (cosim.checks: `kind: system`) and checks that every
scenario file gets with `register_file_check` (cosim.checks: the `expect:` blocks)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from cosim.errors import ScenarioError
from cosim.experiments.scenario_file import check_scenario
from cosim.formats.yaml_files import load_yaml_file
from cosim.sweep.spec import check_sweep

DATA = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class ScenarioKind:
    """required: the keys a file of this kind must have; check(data, source) raises ScenarioError (one line naming
    the file and the key); keys_first: check before the required keys are looked for (unknown keys get their
    did-you-mean before a missing key is named)."""

    required: tuple[str, ...]
    check: Callable[[dict, str], None]
    keys_first: bool = False


KINDS: dict[str, ScenarioKind] = {
    "step": ScenarioKind(("name", "inertias", "target", "simulation", "cases", "nominal_inertia"), check_scenario),
    "stability": ScenarioKind(("name", "inertia", "target", "simulation", "settle", "controllers", "bandwidth_hz",
                               "delay_s"), check_scenario),
    "frequency": ScenarioKind(("name", "controller", "inertia", "position_input", "torque_input"), check_scenario),
    "hysteresis": ScenarioKind(("name", "amplitude", "omega", "samples_per_period", "settings"), check_scenario),
    "sweep": ScenarioKind(("name", "system", "simulation", "parameters", "metrics"), check_sweep, keys_first=True),
}
FILE_CHECKS: list[Callable[[dict, str], None]] = []  # run on every file but sweeps, after its kind's check


def register_kind(name: str, kind: ScenarioKind) -> None:
    """Make `kind: NAME` files loadable (a layer above this one defines the kind)."""
    KINDS[name] = kind


def register_file_check(check: Callable[[dict, str], None]) -> None:
    """Run check(data, source) on every scenario file that is not a sweep, after its kind's own check."""
    if check not in FILE_CHECKS:
        FILE_CHECKS.append(check)


def bundled_scenarios() -> list[Path]:
    """The paper's scenario files, in the order `phd-cosim paper` runs them."""
    return [DATA / name for name in ("t1_t3_steps.yaml", "t4_hardware_steps.yaml", "t4_stability.yaml",
                                     "f1_frequency.yaml", "hysteresis_loops.yaml", "t4_map_bandwidth_delay.yaml",
                                     "t4_map_inertia_delay.yaml")]


def load_scenario(path) -> dict:
    """The scenario as plain data: `kind` known, its keys present, their values of the right type and range."""
    path = Path(path)
    data = load_yaml_file(path, ScenarioError)  # one line; YAML 1.2 numbers (5e-1 is a number)
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a mapping of keys, found {type(data).__name__}")
    name = data.get("kind")
    kind = KINDS.get(name) if isinstance(name, str) else None
    if kind is None:
        raise ScenarioError(f"{path}: kind = {name!r} is not known; it must be one of {sorted(KINDS)}")
    if kind.keys_first:
        kind.check(data, str(path))
    missing = [key for key in kind.required if key not in data]
    if missing:
        raise ScenarioError(f"{path}: a {name} scenario needs the keys {missing}")
    if not kind.keys_first:
        kind.check(data, str(path))
        for check in FILE_CHECKS:
            check(data, str(path))
    data["source"] = str(path)
    return data
