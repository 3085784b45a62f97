"""Gauss-Seidel on the ideal-actuator closed loop equals the exact sampled-data loop: the controller's torque on
the state at t_n, held over the step, integrated exactly on the free inertia (a parabola per step)."""
import numpy as np

from tests.support.closed_loop import closed_loop
from cosim.master.execution import SimulationConfig, simulate

K, BETA, DELTA, NU, J, H = 1288.0835, 0.5658, 0.003, 0.001, 300.0, 1e-3


def test_gauss_seidel_matches_the_exact_zoh_reference(controller_fmu, plant_fmu):
    system = closed_loop(controller_fmu, plant_fmu, dict(q_des=1.0, k=K, beta=BETA, delta=DELTA, nu=NU),
                         dict(J=J, sea_wn=0.0, sea_delay=0.0))
    r = simulate(system, SimulationConfig(stop_time=8.0, step=H, algorithm="gauss-seidel"))
    q, qd, ref = 0.0, 0.0, [0.0]
    for _ in range(len(r) - 1):
        dq, dqd = 1.0 - q, -qd
        tau = K * dq + (K * BETA * abs(dq) + NU) * dqd / (abs(dqd) + DELTA)  # eq. (20)
        q, qd = q + H * qd + 0.5 * H * H * tau / J, qd + H * tau / J
        ref.append(q)
    assert np.max(np.abs(r["plant.q"] - np.array(ref))) < 1e-9
    assert r["plant.q"].max() > 1.3  # it overshoots: the comparison covers the switching of eq. (20)
