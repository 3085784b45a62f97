"""The standard closed loop for tests: PHDController -> ArmPlant, plant q, qd fed back."""
from cosim.system import Component, Connection, System

FEEDBACK = (Connection("plant.q", "ctrl.q"), Connection("plant.qd", "ctrl.qd"), Connection("ctrl.tau", "plant.tau_cmd"))


def closed_loop(controller_fmu, plant_fmu, ctrl: dict, plant: dict, record=("plant.q", "plant.qd", "ctrl.tau")):
    return System(components=(Component("ctrl", controller_fmu.path, ctrl), Component("plant", plant_fmu.path, plant)),
                  connections=FEEDBACK, record=tuple(record))
