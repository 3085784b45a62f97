"""Frequency scenario (F.1, Fig. 7): the impedance Z = external torque / q [N.m/rad] of the controlled joint.

Position as input: only the controller runs, with q = a cos(w t) and qd = -a w sin(w t) as signals and
q_des = qd_des = 0; the arm then needs tau_ext = m q'' - tau, so Z = -m w^2 + (first harmonic of -tau) / a.
Torque as input: the closed loop with a chirp on plant.tau_dist; Z = 1 / H1(q / tau_dist).
"""
from __future__ import annotations

import numpy as np

from cosim.analysis import complex_stiffness_impedance, describing_function, h1_frf
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import Chirp
from cosim.experiments.prescribed_motion import controller_on_sinusoid
from cosim.fmus.standard_loop import standard_closed_loop


def omegas(spec: dict) -> np.ndarray:
    return np.geomspace(spec["from"], spec["to"], spec["count"])


def position_input_impedance(fmus: dict, params: dict, inertia: float, amplitude: float, omega: float,
                             samples_per_period: int, periods: int) -> complex:
    """Z at one frequency with q prescribed."""
    t, tau = controller_on_sinusoid(fmus, params, amplitude, omega, samples_per_period, periods)
    return complex(-inertia * omega ** 2 + describing_function(t, amplitude * np.cos(omega * t), -tau, omega))


def torque_input_impedance(fmus: dict, params: dict, inertia: float, spec: dict, plant: dict) -> dict:
    """Z(w) = 1 / H1 of q over the applied disturbance torque, with the coherence, inside the swept band."""
    chirp = Chirp(spec["amplitude"], spec["omega0"], spec["omega1"], spec["duration"])
    system = standard_closed_loop(fmus["controller"], fmus["plant"], params, {**plant, "J": inertia},
                                  record=("plant.q", "plant.tau_dist"), signals={"plant.tau_dist": chirp})
    r = simulate(system, SimulationConfig(stop_time=spec["duration"], step=spec["step"], progress=False))
    # row k holds q(t_k) and the disturbance held over the step before it
    omega, h, coherence = h1_frf(r["plant.tau_dist"][1:], r["plant.q"][1:], 1.0 / spec["step"], spec["nperseg"])
    band = (omega >= spec["band"]["from"]) & (omega <= spec["band"]["to"])
    return {"omega": omega[band], "z": 1.0 / h[band], "coherence": coherence[band]}


def _points(omega, z, coherence=None) -> list[dict]:
    rows = []
    for i, (w, value) in enumerate(zip(omega, z)):
        row = {"omega": float(w), "re": float(value.real), "im": float(value.imag)}
        if coherence is not None:
            row["coherence"] = float(coherence[i])
        rows.append(row)
    return rows


def run_frequency(scenario: dict, fmus: dict) -> dict:
    params, inertia = scenario["controller"], scenario["inertia"]
    pos, tor = scenario["position_input"], scenario["torque_input"]
    w = omegas(pos["omegas"])
    measured = {}
    for key, law_params in (("position_input", params), ("position_input_ideal", {**params, "law": 3})):
        measured[key] = [position_input_impedance(fmus, law_params, inertia, pos["amplitude"], x,
                                                  pos["samples_per_period"], pos["periods"]) for x in w]
    ideal = torque_input_impedance(fmus, params, inertia, tor, tor["ideal_plant"])
    hardware = torque_input_impedance(fmus, {**params, **tor.get("hardware_controller", {})}, inertia, tor,
                                      tor["hardware_plant"])
    model = complex_stiffness_impedance(w, params["k"], params["beta"], inertia)
    frequency = {
        "position_input": _points(w, measured["position_input"]),
        "position_input_ideal": _points(w, measured["position_input_ideal"]),
        "torque_input": _points(ideal["omega"], ideal["z"], ideal["coherence"]),
        "torque_input_hardware": _points(hardware["omega"], hardware["z"], hardware["coherence"]),
        "model": _points(w, model),
    }
    errors = {key: relative_errors(frequency[key], params, inertia) for key in frequency if key != "model"}
    return {"scenario": scenario["name"], "kind": "frequency", "frequency": frequency, "frequency_error": errors}


def relative_errors(points: list[dict], params: dict, inertia: float) -> dict:
    """|Z - Z_model| / |Z_model| against eq. (24): max and median over the points."""
    w = np.array([p["omega"] for p in points])
    z = np.array([complex(p["re"], p["im"]) for p in points])
    e = np.abs(z - complex_stiffness_impedance(w, params["k"], params["beta"], inertia)) / \
        np.abs(complex_stiffness_impedance(w, params["k"], params["beta"], inertia))
    return {"max": float(e.max()), "median": float(np.median(e))}
