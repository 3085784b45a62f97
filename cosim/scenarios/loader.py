"""Read scenario files (YAML data in cosim/scenarios/data, or any path) and check the keys their kind needs."""
from __future__ import annotations

from pathlib import Path

from ..yaml_files import load_yaml_file
from .validation import ScenarioError, check_scenario


def check_additions(data: dict, source: str) -> None:
    """`expect:` blocks and `kind: system` keys, checked by cosim.checks."""
    from ..checks.scenario_checks import check_checks

    check_checks(data, source)

DATA = Path(__file__).resolve().parent / "data"
REQUIRED = {
    "step": ("name", "inertias", "target", "simulation", "cases", "nominal_inertia"),
    "stability": ("name", "inertia", "target", "simulation", "settle", "controllers", "bandwidth_hz", "delay_s"),
    "frequency": ("name", "controller", "inertia", "position_input", "torque_input"),
    "hysteresis": ("name", "amplitude", "omega", "samples_per_period", "settings"),
    "system": ("name", "ssp", "simulation", "response"),  # an SSP with a step response to check (cosim.checks)
    "sweep": ("name", "system", "simulation", "parameters", "metrics"),  # checked by cosim.sweep.spec
}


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
    kind = data.get("kind")
    if kind not in REQUIRED:
        raise ScenarioError(f"{path}: kind = {kind!r} is not known; it must be one of {sorted(REQUIRED)}")
    if kind == "sweep":  # its own checks: unknown keys first (did-you-mean), then the required ones
        from ..sweep.spec import check_sweep

        check_sweep(data, str(path))
    missing = [key for key in REQUIRED[kind] if key not in data]
    if missing:
        raise ScenarioError(f"{path}: a {kind} scenario needs the keys {missing}")
    if kind != "sweep":
        check_scenario(data, str(path))
        check_additions(data, str(path))
    data["source"] = str(path)
    return data
