"""ArmPlant.fmu against analytic solutions: free inertia, actuator step with delay, undamped pendulum energy."""
import math

import numpy as np
import pytest

from tests.support.plant_runs import run_plant

IDEAL = dict(sea_wn=0.0, sea_delay=0.0)


@pytest.mark.parametrize("J", [1e-4, 0.187, 1e4])
def test_constant_torque_on_a_free_inertia_is_a_parabola(plant_fmu, J):
    tau, q0, qd0 = 0.7 * J ** 0.5, 0.1, -0.2
    r = run_plant(plant_fmu, dict(J=J, q0=q0, qd0=qd0, **IDEAL), 1000, tau_cmd=lambda n: tau)
    t = r["time"]
    assert np.max(np.abs(r["q"] - (q0 + qd0 * t + 0.5 * tau / J * t ** 2))) < 1e-9
    assert np.max(np.abs(r["qd"] - (qd0 + tau / J * t))) < 1e-9 * max(1.0, tau / J)


def sea_step(t, wn, zeta, delay):
    """Unit step response of wn^2/(s^2 + 2 zeta wn s + wn^2), delayed by `delay`."""
    s = np.clip(t - delay, 0.0, None)
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta ** 2)
        y = 1.0 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta * wn / wd * np.sin(wd * s))
    else:  # overdamped: poles p1, p2
        root = math.sqrt(zeta ** 2 - 1.0)
        p1, p2 = -wn * (zeta - root), -wn * (zeta + root)
        y = 1.0 + (p2 * np.exp(p1 * s) - p1 * np.exp(p2 * s)) / (p1 - p2)
    return np.where(t > delay, y, 0.0)


@pytest.mark.parametrize("wn,zeta,delay,h", [
    (188.5, 0.7, 0.001, 1e-3),    # defaults: the delay is one step
    (62.8, 0.7, 0.0025, 1e-3),    # delay between grid points
    (188.5, 0.3, 0.0007, 2e-3),   # delay shorter than a step
    (1e4, 0.7, 0.0, 1e-3),        # stiff torque loop, no delay
    (500.0, 1.5, 0.003, 1e-3),    # overdamped
])
def test_actuator_step_response_is_the_delayed_second_order_response(plant_fmu, wn, zeta, delay, h):
    r = run_plant(plant_fmu, dict(J=1.0, sea_wn=wn, sea_zeta=zeta, sea_delay=delay), 200, h=h,
                  tau_cmd=lambda n: 2.5)
    exact = 2.5 * sea_step(r["time"], wn, zeta, delay)
    assert np.max(np.abs(r["tau_act"] - exact)) < 1e-6 * 2.5


def test_ideal_actuator_applies_the_command_one_delay_later(plant_fmu):
    h = 1e-3
    r = run_plant(plant_fmu, dict(sea_wn=0.0, sea_delay=3 * h), 10, tau_cmd=lambda n: float(n + 1))
    # Row k (t = k h) holds the torque applied over step k - 1: the command of step k - 4, which was k - 3.
    assert list(r["tau_act"]) == [0.0, 0.0, 0.0, 0.0] + [float(k - 3) for k in range(4, 11)]


def test_undamped_pendulum_keeps_its_energy(plant_fmu):
    J, mgl = 0.187, 2.0
    r = run_plant(plant_fmu, dict(J=J, mgl=mgl, q0=1.2, **IDEAL), 10000)
    energy = 0.5 * J * r["qd"] ** 2 + mgl * (1.0 - np.cos(r["q"]))
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-6
    assert np.min(r["q"]) < -1.19 and np.max(r["q"]) > 1.19  # it really swings
