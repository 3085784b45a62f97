"""Results are labelled with the times their values hold: t_n = start + n*h exactly, first row after init."""
from fractions import Fraction

import numpy as np
import pytest

from tests.support.closed_loop import closed_loop
from cosim.master.execution import SimulationConfig, simulate


@pytest.fixture
def system(controller_fmu, plant_fmu):
    return closed_loop(controller_fmu, plant_fmu, dict(q_des=1.0, law=2, k=30.0, b=1.83), dict(q0=0.2))


def test_time_column_is_the_integer_grid(system):
    r = simulate(system, SimulationConfig(stop_time=1.0, step=0.1, algorithm="jacobi"))
    assert r.dtype.names == ("time", "plant.q", "plant.qd", "ctrl.tau")
    exact = [float(Fraction(n, 10)) for n in range(11)]  # the floats nearest to n/10, not n*0.1
    assert r["time"].tolist() == exact and r["time"][-1] == 1.0
    assert r["time"][3] == 0.3 != 3 * 0.1  # a case that would fail with accumulated or multiplied floats


def test_grid_times_read_as_the_decimals_of_the_step(system, tmp_path):
    from cosim.formats.results import read_csv, write_csv

    r = simulate(system, SimulationConfig(start_time=0.2, stop_time=1.5, step=0.1, algorithm="jacobi"))
    path = write_csv(r, tmp_path / "r.csv")
    texts = [line.split(",")[0] for line in path.read_text().splitlines()[1:]]
    assert texts == [repr(round(t, 12)) for t in r["time"].tolist()]  # 0.3, not 0.30000000000000004
    assert texts[:3] == ["0.2", "0.3", "0.4"] and texts[-1] == "1.5"
    assert read_csv(path)["time"].tolist() == r["time"].tolist()


def test_first_row_holds_the_initialized_values(system):
    r = simulate(system, SimulationConfig(stop_time=0.01, step=1e-3))
    assert r["time"][0] == 0.0 and r["plant.q"][0] == 0.2
    assert r["ctrl.tau"][0] == 30.0 * (1.0 - 0.2)  # the controller saw the plant's initial q through the connection


def test_record_every_keeps_every_nth_row(system):
    r = simulate(system, SimulationConfig(stop_time=0.1, step=1e-3, record_every=10))
    assert r["time"].tolist() == [float(Fraction(n, 100)) for n in range(11)] and len(r) == 11


@pytest.mark.parametrize("stop,step", [(1.0, 0.3), (1.0, 0.0), (1.0, -1e-3)])
def test_a_step_that_does_not_divide_the_stop_time_is_refused(system, stop, step):
    with pytest.raises(ValueError, match="step = "):
        simulate(system, SimulationConfig(stop_time=stop, step=step))
