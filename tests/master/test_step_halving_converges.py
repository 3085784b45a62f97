"""Halving the macro step changes the T.1 step response at m = 300 kg.m2 by less than 0.5 overshoot points."""
import pytest

from tests.support.closed_loop import closed_loop
from cosim.analysis.matching import match_pd
from cosim.master.execution import SimulationConfig, simulate


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_t1_overshoot_at_300_is_step_converged(controller_fmu, plant_fmu, algorithm):
    m = match_pd(1000.0, 89.44, 50.0)
    system = closed_loop(controller_fmu, plant_fmu, dict(q_des=1.0, k=m.k_phd, beta=m.beta, delta=0.003, nu=0.001),
                         dict(J=300.0, sea_wn=0.0, sea_delay=0.0), record=("plant.q",))
    overshoot = [100 * (simulate(system, SimulationConfig(stop_time=8.0, step=h, algorithm=algorithm))["plant.q"]
                        .max() - 1.0) for h in (1e-3, 5e-4)]
    assert abs(overshoot[0] - overshoot[1]) < 0.5, overshoot
    assert overshoot[1] == pytest.approx(m.overshoot_pct, abs=2.0)  # and near eq. (6)
