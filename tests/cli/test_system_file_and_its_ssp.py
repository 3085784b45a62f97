"""`phd-cosim simulate system.yaml` and `phd-cosim ssp system.yaml --out X.ssp`: the file, its SSP and the same
system built in Python give identical results; every key is checked."""
import numpy as np
import pytest

from tests.support.cli_run import cli, make_project
from cosim.master.execution import SimulationConfig, simulate
from cosim.formats.results import read_npz
from cosim.master.signals import Step
from cosim.master.system import Component, Connection, System


@pytest.fixture(scope="module")
def project(tmp_path_factory, controller_fmu, plant_fmu):
    return make_project(tmp_path_factory.mktemp("project"), controller_fmu.path, plant_fmu.path)


def test_the_three_fmu_system_equals_its_ssp_and_the_python_api(project):
    system_file = project / "examples" / "disturbed_loop.yaml"
    run = cli("simulate", system_file, "--out", project / "file.npz", "--quiet")
    assert run.returncode == 0, run.stderr
    run = cli("ssp", system_file, "--out", project / "disturbed.ssp")
    assert run.returncode == 0, run.stderr
    assert (project / "disturbed.signals.yaml").is_file()
    run = cli("simulate", project / "disturbed.ssp", "--out", project / "ssp.npz", "--quiet")
    assert run.returncode == 0, run.stderr
    from_file, meta = read_npz(project / "file.npz")
    from_ssp, _ = read_npz(project / "ssp.npz")
    assert from_file.dtype.names == ("time", "plant.q", "ctrl.tau", "plant.tau_dist", "load.tau")
    assert from_file.tobytes() == from_ssp.tobytes() and len(from_file) == 301  # 3 s every 10 ms

    fmus = project / "build" / "fmu"  # the same system written in Python, from the file's comments
    system = System(
        components=(Component("ctrl", fmus / "PHDController.fmu", dict(law=1, k=52.79, beta=0.76, delta=0.314,
                                                                         nu=0.1)),
                    Component("plant", fmus / "ArmPlant.fmu", dict(J=0.187, mgl=0.0)),
                    Component("load", fmus / "LoadDisturbance.fmu", dict(amplitude=1.0, omega=4 * np.pi,
                                                                         t_on=1.0))),
        connections=(Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
                     Connection("ctrl.tau", "plant.tau_cmd"), Connection("load.tau", "plant.tau_dist", gain=2.0)),
        signals={"ctrl.q_des": Step(0.0, 0.5)}, record=("plant.q", "ctrl.tau", "plant.tau_dist", "load.tau"))
    api = simulate(system, SimulationConfig(stop_time=3.0, step=0.001, record_every=10, progress=False))
    assert api.tobytes() == from_file.tobytes()
    t = from_file["time"]  # the disturbance is what its equation says, and the connection's gain applies
    assert np.allclose(from_file["load.tau"], np.where(t < 1.0, 0.0, np.sin(4 * np.pi * (t - 1.0))), atol=1e-12)
    # the plant steps before the load (declaration order), so its input holds 2 * load.tau of one step earlier
    earlier = t - 0.001
    expected = np.where(earlier < 1.0, 0.0, 2.0 * np.sin(4 * np.pi * (earlier - 1.0)))
    assert np.allclose(from_file["plant.tau_dist"], expected, atol=1e-12)
    assert np.max(np.abs(from_file["load.tau"])) > 0.99 and meta["units"]["plant.q"] == "rad"


def test_the_standard_loop_file_equals_export_ssp(project, tmp_path):
    run = cli("simulate", project / "examples" / "standard_loop.yaml", "--out", tmp_path / "file.npz", "--quiet",
              "--set", "plant.J=0.5")
    assert run.returncode == 0, run.stderr
    assert cli("export-ssp", "--out", tmp_path / "loop.ssp", "--set", "ctrl.law=2", "--set", "ctrl.k=30",
               "--set", "ctrl.b=1.83", "--set", "plant.J=0.5").returncode == 0
    run = cli("simulate", tmp_path / "loop.ssp", "--step", "0.001", "--out", tmp_path / "ssp.npz", "--quiet",
              "--record", "plant.q", "plant.qd", "plant.tau_act", "ctrl.tau")
    assert run.returncode == 0, run.stderr
    a, b = read_npz(tmp_path / "file.npz")[0], read_npz(tmp_path / "ssp.npz")[0]
    assert a.tobytes() == b.tobytes() and 0.3 < a["plant.q"].max() < 2.0


BASE = """components:
  ctrl: {fmu: ../build/fmu/PHDController.fmu, start: {law: 2}}
  plant: {fmu: ../build/fmu/ArmPlant.fmu}
connections:
  - {from: ctrl.tau, to: plant.tau_cmd}
experiment: {stop_time: 0.1, step: 0.001}
"""


@pytest.mark.parametrize("old,new,message", [
    ("components:", "component:", "unknown key 'component'"),
    ("start: {law: 2}", "strat: {law: 2}", "components.ctrl: unknown key 'strat'"),
    ("{from: ctrl.tau,", "{form: ctrl.tau,", "connections[0]: unknown key 'form'"),
    ("to: plant.tau_cmd}", "to: plant.tau_cmd, gain: fast}", "connections[0].gain = 'fast' is not allowed"),
    ("step: 0.001", "step: -0.001", "experiment.step = -0.001 is not allowed; it must be a positive number"),
    ("step: 0.001", "stepsize: 0.001", "experiment: unknown key 'stepsize'"),
    ("ArmPlant.fmu}", "Armplant.fmu}", "components.plant.fmu:"),
    ("{law: 2}", "{law: [2]}", "components.ctrl.start.law = [2] is not allowed"),
    ("to: plant.tau_cmd", "to: plant.torque", "component 'plant' has no variable 'torque'"),
    ("stop_time: 0.1, step: 0.001}", "stop_time: 0.1, step: 0.001, algorithm: newton}",
     "experiment.algorithm = 'newton' is not known"),
])
def test_a_bad_system_file_is_refused_in_one_line_naming_the_key(project, tmp_path, old, new, message):
    assert old in BASE
    path = project / "examples" / f"bad_{tmp_path.name}.yaml"
    path.write_text(BASE.replace(old, new))
    for command in (["simulate", path, "--out", tmp_path / "r.csv"], ["ssp", path, "--out", tmp_path / "x.ssp"]):
        run = cli(*command)
        assert run.returncode == 2 and message in run.stderr and run.stderr.count("\n") == 1, run.stderr
        assert str(path) in run.stderr
        assert not (tmp_path / "r.csv").exists() and not (tmp_path / "x.ssp").exists()


def test_the_good_base_file_runs(project, tmp_path):
    """The cases above fail because of their one change, not because the base file is bad."""
    path = project / "examples" / "good_base.yaml"
    path.write_text(BASE)
    assert cli("simulate", path, "--out", tmp_path / "r.csv", "--quiet").returncode == 0
    assert cli("ssp", path, "--out", tmp_path / "x.ssp").returncode == 0


def test_a_signal_that_signal_source_cannot_carry_needs_signals_beside(project, tmp_path):
    """A CSV table stays in the signals file only when asked: without --signals-beside the SSP would run without
    it in other tools, so it is refused in one line naming the input and the option."""
    (project / "examples" / "table.csv").write_text("time,v\n0,0\n1,1\n")
    path = project / "examples" / "with_table.yaml"
    path.write_text(BASE + "signals:\n  ctrl.q_des: {kind: table, csv: table.csv}\n")
    run = cli("ssp", path, "--out", tmp_path / "x.ssp")
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and not (tmp_path / "x.ssp").exists(), run.stderr
    assert "ctrl.q_des: kind 'table' cannot be carried by SignalSource.fmu" in run.stderr
    assert "--signals-beside" in run.stderr and str(path) in run.stderr
    run = cli("ssp", path, "--out", tmp_path / "x.ssp", "--signals-beside")
    assert run.returncode == 0 and "kind: table" in (tmp_path / "x.signals.yaml").read_text(), run.stderr
    run = cli("simulate", tmp_path / "x.ssp", "--out", tmp_path / "r.csv", "--quiet", "--record", "ctrl.q_des")
    assert run.returncode == 0, run.stderr


def test_the_ssp_of_a_system_file_with_signals_holds_them_as_signal_sources(project, tmp_path):
    path = project / "examples" / "with_step.yaml"
    path.write_text(BASE + "signals:\n  ctrl.q_des: {kind: step, time: 0.05, after: 0.3}\n")
    run = cli("ssp", path, "--out", tmp_path / "x.ssp")
    assert run.returncode == 0, run.stderr
    from cosim.formats.ssp import read_ssp

    system = read_ssp(tmp_path / "x.ssp", tmp_path / "fmus")
    assert [c.name for c in system.components] == ["ctrl", "plant", "signal_ctrl_q_des"]
    assert ("signal_ctrl_q_des.y", "ctrl.q_des") in [(c.source, c.target) for c in system.connections]
    assert "signals: {}" in (tmp_path / "x.signals.yaml").read_text()   # the step stays beside


def test_export_ssp_signals_beside_needs_a_signals_file(tmp_path):
    run = cli("export-ssp", "--out", tmp_path / "x.ssp", "--signals-beside")
    assert run.returncode == 2 and "--signals-beside needs --signals FILE" in run.stderr and run.stderr.count("\n") == 1


@pytest.mark.parametrize("record", ["", "record: [plant.q, ctrl.tau]\n"])
def test_the_ssp_of_a_system_file_records_what_the_system_file_records(project, tmp_path, record):
    """Without `record:` the system file records every output of its components; its SSP holds one more component
    per signal (SignalSource), whose `y` must not become a column: both CSVs are the same bytes."""
    path = project / "examples" / "step_default_record.yaml"
    path.write_text(BASE + record + "signals:\n  ctrl.q_des: {kind: step, time: 0.05, after: 0.3}\n")
    assert cli("simulate", path, "--out", tmp_path / "file.csv", "--quiet").returncode == 0
    assert cli("ssp", path, "--out", tmp_path / "x.ssp").returncode == 0
    run = cli("simulate", tmp_path / "x.ssp", "--out", tmp_path / "ssp.csv", "--quiet")
    assert run.returncode == 0, run.stderr
    header = (tmp_path / "ssp.csv").read_text().splitlines()[0]
    assert "signal_ctrl_q_des" not in header and ("plant.qd_meas" in header) == (record == ""), header
    assert (tmp_path / "ssp.csv").read_bytes() == (tmp_path / "file.csv").read_bytes()


@pytest.mark.parametrize("algorithm,file_row,ssp_row", [
    # y = 2 u, u a step 0 -> 1 at t = 0.25 s, step 0.125 s: the row at t = 0.25 s
    ("gauss-seidel", 0.0, 2.0),  # the master's signal holds f(t_n) over the step; SignalSource steps first: f(t_n+1)
    ("jacobi-exchange-after-step", 2.0, 2.0),
    ("jacobi-exchange-before-step", 0.0, 0.0),
])
def test_a_signal_on_a_feedthrough_input_in_the_ssp_is_one_step_early_only_under_gauss_seidel(
        gain_fmu, tmp_path, algorithm, file_row, ssp_row):
    """docs/system-file.md: the one exception to "the SSP gives the system file's result"."""
    path = tmp_path / "gain.yaml"
    path.write_text(f"components:\n  g: {{fmu: {gain_fmu.path}, start: {{k: 2.0}}}}\n"
                    "signals:\n  g.u: {kind: step, time: 0.25, after: 1.0}\n"
                    "experiment: {stop_time: 0.5, step: 0.125}\nrecord: [g.y]\n")
    assert cli("ssp", path, "--out", tmp_path / "gain.ssp").returncode == 0
    rows = {}
    for source in (path, tmp_path / "gain.ssp"):
        run = cli("simulate", source, "--algorithm", algorithm, "--out", tmp_path / "r.csv", "--quiet")
        assert run.returncode == 0, run.stderr
        rows[source.suffix] = [line.split(",") for line in (tmp_path / "r.csv").read_text().splitlines()[1:]]
    for suffix, expected in ((".yaml", file_row), (".ssp", ssp_row)):
        assert [float(v) for t, v in rows[suffix]] == [0.0, 0.0, expected, 2.0, 2.0], (suffix, rows[suffix])
