"""Drive ArmPlant.fmu alone through fmpy with held inputs; rows are the outputs at t = 0, h, ..., n*h."""
from __future__ import annotations

from typing import Callable

import numpy as np

OUTPUTS = ("q", "qd", "q_meas", "qd_meas", "tau_act")


def run_plant(plant_fmu, params: dict, steps: int, h: float = 1e-3,
              tau_cmd: Callable[[int], float] = lambda n: 0.0,
              tau_dist: Callable[[int], float] = lambda n: 0.0) -> dict[str, np.ndarray]:
    """tau_cmd(n), tau_dist(n) are held over step n, [n*h, (n+1)*h]."""
    p = plant_fmu.instance("plant")
    try:
        p.initialize(**params)
        rows = [[p.get(name) for name in OUTPUTS]]
        for n in range(steps):
            p.set(tau_cmd=tau_cmd(n), tau_dist=tau_dist(n))
            p.step(n * h, h)
            rows.append([p.get(name) for name in OUTPUTS])
    finally:
        p.free()
    table = np.array(rows)
    return {"time": np.arange(steps + 1) * h, **{name: table[:, i] for i, name in enumerate(OUTPUTS)}}
