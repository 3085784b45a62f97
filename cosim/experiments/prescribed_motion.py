"""The controller alone with its measured position prescribed as q = a cos(w t), qd = -a w sin(w t), and
q_des = qd_des = 0: the setting of the describing function (Figs. 1, 2 and the position-input part of Fig. 7)."""
from __future__ import annotations

import math

import numpy as np

from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import Sine
from cosim.master.system import Component, System


def controller_on_sinusoid(fmus: dict, params: dict, amplitude: float, omega: float, samples_per_period: int,
                           periods: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], tau [N.m]) over whole periods: t are the step starts and tau the torque computed from the inputs
    of that instant (the controller's output after step n belongs to the inputs of t_n)."""
    period = 2.0 * math.pi / omega
    system = System(components=(Component("ctrl", fmus["controller"], params),),
                    signals={"ctrl.q": Sine(amplitude, omega, phase=math.pi / 2),
                             "ctrl.qd": Sine(-amplitude * omega, omega)},
                    record=("ctrl.tau",))
    r = simulate(system, SimulationConfig(stop_time=periods * period, step=period / samples_per_period,
                                          progress=False))
    return r["time"][:-1], r["ctrl.tau"][1:]
