"""Run one scenario file through the master and the FMUs: dispatch on its kind."""
from __future__ import annotations

from cosim.experiments.frequency import run_frequency
from cosim.experiments.hysteresis import run_hysteresis
from cosim.experiments.loader import load_scenario
from cosim.experiments.stability import run_stability
from cosim.experiments.start_values import check_scenario_start_values
from cosim.experiments.step import run_step
from cosim.experiments.sweep_scenario import run_sweep_scenario

RUNNERS = {"step": run_step, "stability": run_stability, "frequency": run_frequency, "hysteresis": run_hysteresis,
           "sweep": run_sweep_scenario}


def run_scenario(path, fmus: dict) -> dict:
    """The scenario's results; fmus: {'controller': PHDController.fmu, 'plant': ArmPlant.fmu}. Arrays for the
    figures are under 'traces' / 'loops' / 'maps'; everything else is JSON data."""
    scenario = load_scenario(path)
    check_scenario_start_values(scenario, fmus)
    result = RUNNERS[scenario["kind"]](scenario, fmus)
    result["source"] = scenario["source"]
    return result
