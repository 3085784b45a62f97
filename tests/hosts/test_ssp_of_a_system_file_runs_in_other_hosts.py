"""`phd-cosim ssp system.yaml` writes a self-contained SSP: the system file's step on ctrl.q_des travels inside it
as SignalSource.fmu, so ecos and FMPy's simulate_ssp run the experiment the master runs from the system file (ecos
ran it as q_des = 0 when the step stayed in a signals file beside the SSP)."""
import numpy as np
import pytest

from cosim.formats.system_file import read_system_file
from cosim.master.execution import SimulationConfig, simulate
from tests.support.cli_run import cli
from tests.support.other_hosts import ecos_run

pytestmark = pytest.mark.hosts
H, N = 0.001, 1000
SYSTEM = """
components:
  ctrl: {{fmu: {ctrl}, start: {{law: 1, k: 60.0, beta: 0.9, delta: 0.01, nu: 0.01}}}}
  plant: {{fmu: {plant}, start: {{sea_delay: 0.0}}}}   # no transport delay: it would hang on FMPy's summed time
connections:
  - {{from: plant.q_meas, to: ctrl.q}}
  - {{from: plant.qd_meas, to: ctrl.qd}}
  - {{from: ctrl.tau, to: plant.tau_cmd}}
signals:
  ctrl.q_des: {{kind: step, time: 0.1, after: 0.3}}
experiment: {{stop_time: 1.0, step: 0.001}}
"""


@pytest.fixture(scope="module")
def written(tmp_path_factory, controller_fmu, plant_fmu):
    folder = tmp_path_factory.mktemp("ssp_hosts")
    path = folder / "loop.yaml"
    path.write_text(SYSTEM.format(ctrl=controller_fmu.path, plant=plant_fmu.path))
    run = cli("ssp", path, "--out", folder / "loop.ssp")
    assert run.returncode == 0, run.stderr
    system, _ = read_system_file(path)
    from dataclasses import replace

    master = simulate(replace(system, record=("plant.q",)),
                      SimulationConfig(stop_time=N * H, step=H, algorithm="jacobi", progress=False))
    return folder / "loop.ssp", master["plant.q"]


def test_the_step_runs_in_ecos_as_in_the_master(written):
    ssp, q = written
    theirs = ecos_run("plant.q", N, H, ssp=ssp)
    assert np.max(np.abs(theirs - q)) < 1e-9
    assert q[99] == 0.0 and np.max(q) > 0.33   # the step at 0.1 s moved the arm past its 0.3 rad target


def test_the_step_runs_in_fmpy_as_in_the_master(written):
    from fmpy.ssp.simulation import simulate_ssp

    from tests.formats.test_ssp_runs_in_fmpy import fmpy_parameters

    ssp, q = written
    theirs = simulate_ssp(str(ssp), stop_time=N * H, step_size=H, parameter_set=fmpy_parameters(ssp))
    # FMPy's row k holds the values after the step from k h; its time is summed, so it may make one row more
    assert np.max(np.abs(theirs["plant.q_meas"][:N] - written_q_meas(ssp))) < 1e-9


def written_q_meas(ssp):
    """plant.q_meas in this master from the SSP itself (Jacobi), rows 1 .. N."""
    import tempfile

    from cosim.formats.ssp import read_ssp

    with tempfile.TemporaryDirectory() as folder:
        system = read_ssp(ssp, folder)
        from dataclasses import replace

        r = simulate(replace(system, record=("plant.q_meas",)),
                     SimulationConfig(stop_time=N * H, step=H, algorithm="jacobi", progress=False))
    return r["plant.q_meas"][1:]


def test_with_signals_beside_ecos_never_sees_the_step(written, tmp_path):
    """The option that keeps the old layout: ecos reads no signals file, so the arm stays at 0 (what the report
    saw); the master reads the file beside and runs the step."""
    ssp, q = written
    run = cli("ssp", ssp.with_suffix(".yaml"), "--out", tmp_path / "beside.ssp", "--signals-beside")
    assert run.returncode == 0 and (tmp_path / "beside.signals.yaml").is_file(), run.stderr
    assert np.max(np.abs(ecos_run("plant.q", N, H, ssp=tmp_path / "beside.ssp"))) == 0.0
    run = cli("simulate", tmp_path / "beside.ssp", "--algorithm", "jacobi", "--out", tmp_path / "r.csv", "--quiet")
    assert run.returncode == 0, run.stderr
    table = np.genfromtxt(tmp_path / "r.csv", delimiter=",", names=True, deletechars="")
    assert np.max(np.abs(table["plant.q"] - q)) == 0.0
