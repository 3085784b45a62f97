"""Results are labelled with the times their values hold: t_n = start + n*h exactly, first row after init."""
import numpy as np
import pytest

from closed_loop import closed_loop
from cosim.execution import SimulationConfig, simulate


@pytest.fixture
def system(controller_fmu, plant_fmu):
    return closed_loop(controller_fmu, plant_fmu, dict(q_des=1.0, law=2, k=30.0, b=1.83), dict(q0=0.2))


def test_time_column_is_the_integer_grid(system):
    r = simulate(system, SimulationConfig(stop_time=1.0, step=0.1, algorithm="jacobi"))
    assert r.dtype.names == ("time", "plant.q", "plant.qd", "ctrl.tau")
    assert np.array_equal(r["time"], np.arange(11) * 0.1) and r["time"][-1] == 1.0


def test_first_row_holds_the_initialized_values(system):
    r = simulate(system, SimulationConfig(stop_time=0.01, step=1e-3))
    assert r["time"][0] == 0.0 and r["plant.q"][0] == 0.2
    assert r["ctrl.tau"][0] == 30.0 * (1.0 - 0.2)  # the controller saw the plant's initial q through the connection


def test_record_every_keeps_every_nth_row(system):
    r = simulate(system, SimulationConfig(stop_time=0.1, step=1e-3, record_every=10))
    assert np.allclose(r["time"], np.arange(11) * 0.01, rtol=0, atol=1e-15) and len(r) == 11


@pytest.mark.parametrize("stop,step", [(1.0, 0.3), (1.0, 0.0), (1.0, -1e-3)])
def test_a_step_that_does_not_divide_the_stop_time_is_refused(system, stop, step):
    with pytest.raises(ValueError, match="step = "):
        simulate(system, SimulationConfig(stop_time=stop, step=step))
