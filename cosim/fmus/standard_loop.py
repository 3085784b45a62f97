"""The standard closed loop: PHDController drives ArmPlant's actuator from the plant's encoder readings."""
from __future__ import annotations

from cosim.master.system import Component, Connection, System

FEEDBACK = (Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
            Connection("ctrl.tau", "plant.tau_cmd"))
RECORD = ("plant.q", "plant.qd", "plant.tau_act", "ctrl.tau")


def standard_closed_loop(controller_fmu, plant_fmu, ctrl: dict | None = None, plant: dict | None = None,
                         record=RECORD, signals: dict | None = None) -> System:
    """Components `ctrl` and `plant` with the given start values; with an ideal encoder (the plant's default)
    the controller sees the true q and qd."""
    return System(components=(Component("ctrl", controller_fmu, dict(ctrl or {})),
                              Component("plant", plant_fmu, dict(plant or {}))),
                  connections=FEEDBACK, record=tuple(record), signals=dict(signals or {}))
