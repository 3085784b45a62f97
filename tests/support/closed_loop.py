"""The standard closed loop for tests, from the FMU fixtures (cosim.fmus.standard_loop)."""
from cosim.fmus.standard_loop import standard_closed_loop


def closed_loop(controller_fmu, plant_fmu, ctrl: dict, plant: dict, record=("plant.q", "plant.qd", "ctrl.tau")):
    return standard_closed_loop(controller_fmu.path, plant_fmu.path, ctrl, plant, record)
