"""Step scenarios (T.1-T.4): PHD and PD on several inertias, overshoot against the paper's predictions."""
from __future__ import annotations

import numpy as np

from cosim.analysis import (match_pd, pd_damped_frequency, pd_damping_ratio, pd_overshoot_pct, phd_damped_frequency,
                            phd_overshoot_pct, step_metrics)
from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop


def controllers(case: dict, nominal_inertia: float) -> dict[str, dict]:
    """PHD and PD parameters of a case; PHD from eqs. (12)-(13) when `match_pd` is set."""
    pd = {"law": 2, **case["pd"]}
    phd = {k: v for k, v in case["phd"].items() if k != "match_pd"}
    if case["phd"].get("match_pd"):
        m = match_pd(pd["k"], pd["b"], nominal_inertia)
        phd.update(k=m.k_phd, beta=m.beta)
    return {"PHD": {"law": 1, **phd}, "PD": pd}


def predicted_overshoot(controller: str, params: dict, inertia: float) -> float | None:
    """Eq. (6) for PHD (any inertia), eq. (11) for PD on this inertia; None where PD does not overshoot."""
    if controller == "PHD":
        return phd_overshoot_pct(params["beta"])
    zeta = pd_damping_ratio(params["k"], params["b"], inertia)
    return pd_overshoot_pct(zeta) if zeta < 1.0 else None


def predicted_damped_frequency(controller: str, params: dict, inertia: float) -> float | None:
    """Eq. (10) for PHD, eq. (11) for PD on this inertia [rad/s]; None where PD does not oscillate."""
    if controller == "PHD":
        return phd_damped_frequency(params["k"], params["beta"], inertia)
    zeta = pd_damping_ratio(params["k"], params["b"], inertia)
    return pd_damped_frequency(params["k"], zeta, inertia) if zeta < 1.0 else None


def step_system(fmus: dict, scenario: dict, params: dict, inertia: float, plant: dict | None = None):
    """The System of one run: the standard loop with a step of `target` on q_des at t = 0 (its start value)."""
    return standard_closed_loop(fmus["controller"], fmus["plant"],
                                {**scenario.get("controller", {}), **params, "q_des": scenario["target"]},
                                {**scenario.get("plant", {}), **(plant or {}), "J": inertia},
                                record=("plant.q", "ctrl.tau"))


def response_metrics(time: np.ndarray, q: np.ndarray, tau: np.ndarray, target: float) -> dict:
    """Step metrics of q(t) [rad] toward target, with the final error |q(end) - target| [rad], the largest |tau|
    [N.m] and the controller's work sum |tau_n (q_n+1 - q_n)| [J] (tau held over each step)."""
    m = step_metrics(time, q, target=target)
    return {"overshoot_pct": m.overshoot_pct, "peak_time_s": m.peak_time, "damped_frequency": m.damped_frequency,
            "settling_time_s": m.settling_time, "final_error": float(abs(q[-1] - target)),
            "max_torque": float(np.max(np.abs(tau))), "energy_J": float(np.sum(np.abs(tau[:-1] * np.diff(q))))}


def step_response(fmus: dict, scenario: dict, params: dict, inertia: float, plant: dict | None = None) -> np.ndarray:
    """One run: the standard loop with a step of `target` on q_des at t = 0 (its start value)."""
    system = step_system(fmus, scenario, params, inertia, plant)
    sim = scenario["simulation"]
    return simulate(system, SimulationConfig(stop_time=sim["stop_time"], step=sim["step"],
                                             algorithm=sim.get("algorithm", "gauss-seidel"), progress=False))


def run_step(scenario: dict, fmus: dict) -> dict:
    rows, gains, traces = [], [], []
    for case in scenario["cases"]:
        params = controllers(case, scenario["nominal_inertia"])
        printed = case.get("printed", {})
        gains.append({"case": case["name"], "k_phd": params["PHD"]["k"], "beta": params["PHD"]["beta"],
                      "printed_k_phd": printed.get("k"), "printed_beta": printed.get("beta"),
                      "pd_k": params["PD"]["k"], "pd_b": params["PD"]["b"]})
        for controller, p in params.items():
            for inertia in scenario["inertias"]:
                r = step_response(fmus, scenario, p, inertia)
                rows.append({"case": case["name"], "controller": controller, "inertia": float(inertia),
                             **response_metrics(r["time"], r["plant.q"], r["ctrl.tau"], scenario["target"]),
                             "predicted_overshoot_pct": predicted_overshoot(controller, p, inertia),
                             "predicted_damped_frequency": predicted_damped_frequency(controller, p, inertia)})
                traces.append({"case": case["name"], "controller": controller, "inertia": float(inertia),
                               "time": r["time"], "q": r["plant.q"]})
    return {"scenario": scenario["name"], "kind": "step", "step": rows, "gains": gains, "traces": traces}
