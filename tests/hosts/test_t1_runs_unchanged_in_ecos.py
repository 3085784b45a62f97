"""Across tool boundaries: T.1 at the three inertias, exported as SSP, run in ecos; its overshoots equal the
master's Jacobi results within 1e-6 (values read through ecos's API)."""
import pytest

from cosim.analysis import match_pd, step_metrics
from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import write_ssp
from tests.support.other_hosts import ecos_run

pytestmark = pytest.mark.hosts
H, STOP = 1e-3, 4.0


@pytest.mark.parametrize("inertia", [15.0, 50.0, 300.0])
def test_t1_overshoot_in_ecos_equals_jacobi(controller_fmu, plant_fmu, tmp_path, inertia):
    m = match_pd(1000.0, 89.44, 50.0)
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path,
                                  {"q_des": 1.0, "k": m.k_phd, "beta": m.beta, "delta": 0.003, "nu": 0.001},
                                  {"J": inertia, "sea_wn": 0.0, "sea_delay": 0.0}, record=("plant.q",))
    master = simulate(system, SimulationConfig(stop_time=STOP, step=H, algorithm="jacobi"))
    q = ecos_run("plant.q", round(STOP / H), H, ssp=write_ssp(system, tmp_path / "t1.ssp", stop_time=STOP))
    ours = step_metrics(master["time"], master["plant.q"], 1.0).overshoot_pct
    theirs = step_metrics(master["time"], q, 1.0).overshoot_pct
    assert abs(ours - theirs) < 1e-6 and ours > 50.0, (ours, theirs)
