"""Hysteresis loops (Figs. 1, 2): the controller's torque against dq = q_des - q for q = a cos(w t), q_des = 0."""
from __future__ import annotations

import numpy as np

from cosim.experiments.prescribed_motion import controller_on_sinusoid


def loop(fmus: dict, params: dict, amplitude: float, omega: float, samples: int) -> dict:
    """One period: t [s], dq [rad], tau [N.m] and the phase of each sample ('reactive' while |dq| grows,
    'proactive' while it shrinks), the torque after step n paired with the inputs of t_n."""
    t, tau = controller_on_sinusoid(fmus, {"law": 1, **params}, amplitude, omega, samples)
    dq, dqd = -amplitude * np.cos(omega * t), amplitude * omega * np.sin(omega * t)
    phase = np.where(dq * dqd > 0, "reactive", "proactive")
    return {"t": t, "dq": dq, "tau": tau, "phase": phase}


def dissipated_energy(dq: np.ndarray, tau: np.ndarray) -> float:
    """Area inside the loop, the energy the controller absorbs per period [J]: |closed integral of tau d(dq)|."""
    closed_dq, closed_tau = np.append(dq, dq[0]), np.append(tau, tau[0])
    return float(abs(np.sum(0.5 * (closed_tau[1:] + closed_tau[:-1]) * np.diff(closed_dq))))


def run_hysteresis(scenario: dict, fmus: dict) -> dict:
    loops, summary = [], []
    for setting in scenario["settings"]:
        params = {k: v for k, v in setting.items() if k != "name"}
        result = loop(fmus, params, scenario["amplitude"], scenario["omega"], scenario["samples_per_period"])
        loops.append({"name": setting["name"], **result})
        summary.append({"name": setting["name"], **params,
                        "dissipated_energy_J": dissipated_energy(result["dq"], result["tau"])})
    return {"scenario": scenario["name"], "kind": "hysteresis", "hysteresis": summary, "loops": loops}
