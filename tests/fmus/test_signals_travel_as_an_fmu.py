"""SignalSource.fmu (built by `phd-cosim build`) carries the experiment's signals into an SSP: the standard loop
with a step at t = 0.5 s on q_des and a chirp on the disturbance torque, exported with `export-ssp --signals`, runs
in ecos with the master's own Jacobi results (signals evaluated by the master) within 1e-9, and in the master with
its Gauss-Seidel results bit for bit."""
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.fmus.signal_sources import signal_parameters
from cosim.master.signals import Chirp, Ramp, Sine, Step, Table
from cosim.formats.ssp import read_ssp
from cosim.master.system import Component, System
from cosim.fmus.build import build_signal_source
from tests.support.other_hosts import ecos_run

H, STOP = 1e-3, 2.0
SIGNALS_FILE = """signals:
  ctrl.q_des: {kind: step, time: 0.5, after: 1.0}
  plant.tau_dist: {kind: chirp, amplitude: 0.5, omega0: 4.0, omega1: 40.0, duration: 1.5, sweep: exponential}
"""


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("signals_ssp")
    (folder / "signals.yaml").write_text(SIGNALS_FILE)
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "export-ssp", "--out", str(folder / "loop.ssp"),
                          "--signals", str(folder / "signals.yaml"), "--set", "plant.J=0.187",
                          "--stop-time", str(STOP)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return folder / "loop.ssp"


def own_signals(controller_fmu, plant_fmu, algorithm):
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, {}, {"J": 0.187},
                                  record=("plant.q",),
                                  signals={"ctrl.q_des": Step(0.5, 1.0),
                                           "plant.tau_dist": Chirp(0.5, 4.0, 40.0, 1.5, sweep="exponential")})
    return simulate(system, SimulationConfig(stop_time=STOP, step=H, algorithm=algorithm))["plant.q"]


def test_the_exported_ssp_holds_one_signal_source_per_signal(exported, tmp_path):
    system = read_ssp(exported, tmp_path)
    names = sorted(c.name for c in system.components)
    assert names == ["ctrl", "plant", "signal_ctrl_q_des", "signal_plant_tau_dist"], names
    assert {(c.source, c.target) for c in system.connections} >= {("signal_ctrl_q_des.y", "ctrl.q_des"),
                                                                    ("signal_plant_tau_dist.y", "plant.tau_dist")}


@pytest.mark.hosts
def test_ecos_runs_the_signals_as_the_master_does_on_jacobi_steps(exported, controller_fmu, plant_fmu):
    master = own_signals(controller_fmu, plant_fmu, "jacobi")
    assert master.max() > 1.1 and abs(master[450]) < 0.1  # the step at 0.5 s moved the arm, not before
    assert np.max(np.abs(ecos_run("plant.q", round(STOP / H), H, ssp=exported) - master)) < 1e-9


def test_the_master_runs_the_exported_ssp_bit_for_bit_as_with_its_own_signals(exported, controller_fmu,
                                                                               plant_fmu, tmp_path):
    system = replace(read_ssp(exported, tmp_path), record=("plant.q",))
    ssp = simulate(system, SimulationConfig(stop_time=STOP, step=H))["plant.q"]
    assert np.array_equal(ssp, own_signals(controller_fmu, plant_fmu, "gauss-seidel"))


@pytest.fixture(scope="module")
def signal_source(tmp_path_factory):
    return build_signal_source(tmp_path_factory.mktemp("signal_source"))


def test_the_signal_source_fmu_validates(signal_source):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(signal_source)) == []


@pytest.mark.parametrize("signal", [Step(0.25, 2.0, -1.0), Ramp(3.0, 0.1, 0.5, 0.3), Ramp(-1.0),
                                    Sine(2.0, 7.0, 0.3, 0.1, 0.05), Chirp(1.0, 2.0, 30.0, 0.8),
                                    Chirp(1.0, 2.0, 30.0, 0.8, 0.1, "exponential")])
def test_the_signal_source_fmu_outputs_the_signal_on_the_grid(signal, signal_source):
    """After initialization f(0), after the n-th step f(n h) with n h exact: cosim.master.signals' values, bit for bit."""
    system = System(components=(Component("s", signal_source, signal_parameters("x.u", signal)),),
                    record=("s.y",))
    r = simulate(system, SimulationConfig(stop_time=1.0, step=0.01))
    assert np.array_equal(r["s.y"], [signal(n / 100) for n in range(101)])  # t_n = n/100 exactly, rounded once
    assert len(set(r["s.y"])) > 1  # the signal changed on the way


def test_tables_and_callables_are_refused_by_input_name():
    with pytest.raises(ValueError, match="signal on ctrl.q_des: kind 'table' cannot be carried"):
        signal_parameters("ctrl.q_des", Table((0.0, 1.0), (0.0, 1.0)))


def test_export_with_a_bad_signals_file_is_refused_in_one_line(tmp_path):
    (tmp_path / "s.yaml").write_text("signals:\n  arm.tau: {kind: step, time: 0.1, after: 1.0}\n")
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "export-ssp", "--out", str(tmp_path / "x.ssp"),
                          "--signals", str(tmp_path / "s.yaml")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 2 and "no component named 'arm'" in run.stderr and str(tmp_path / "s.yaml") in \
        run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert not (tmp_path / "x.ssp").exists()


def test_build_writes_the_signal_source_beside_the_other_two(tmp_path):
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "build", "--out", str(tmp_path)], capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in tmp_path.glob("*.fmu")) == ["ArmPlant.fmu", "PHDController.fmu",
                                                               "SignalSource.fmu"]
    assert run.stdout.split() == [str(tmp_path / n) for n in ("PHDController.fmu", "ArmPlant.fmu",
                                                              "SignalSource.fmu")]
