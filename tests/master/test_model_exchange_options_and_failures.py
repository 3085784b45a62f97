"""Model-exchange runs from the command line: `simulate X.fmu` on an ME-only FMU runs as `fmpy simulate` does (its
solver, tolerance and output grid); solver options and system-file keys with a typo are refused in one line (exit
2) before any work; a NaN derivative or event indicator, an event iteration that does not converge and a solver
that cannot take a step end the run with exit 1, the rows so far kept, one line naming the component, what failed
and the time; SIGINT and the timeout still stop an ME run at a step boundary."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import fmpy
import numpy as np
import pytest

from cosim.formats.results import read_csv
from cosim.master.execution import RunTimeout, SimulationConfig, simulate
from cosim.master.system import Component, System
from tests.support.cli_run import cli

pytestmark = pytest.mark.timeout(180)
ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("kind", ["bouncing_ball", "oscillator"])
def test_simulate_an_me_only_fmu_as_fmpy_simulate_does(request, tmp_path, kind):
    """No options: fmpy's defaults for ME (CVode, rtol = the DefaultExperiment's tolerance or 1e-5, its output
    grid); the same rows within the solvers' error at that tolerance (fmpy's own error at rtol 1e-6 against the
    closed forms is ~2e-5 m, test_me_fmus_of_other_makers)."""
    fmu = request.getfixturevalue(f"me_{kind}_fmu").path
    done = cli("simulate", fmu, "--out", tmp_path / "ours.csv", "--quiet")
    assert done.returncode == 0, done.stderr
    ours = read_csv(tmp_path / "ours.csv")
    theirs = fmpy.simulate_fmu(str(fmu), record_events=False)
    assert len(ours) == len(theirs) and np.max(np.abs(ours["time"] - theirs["time"])) < 1e-12
    identifier = fmpy.read_model_description(str(fmu)).modelExchange.modelIdentifier
    for name in theirs.dtype.names[1:]:
        scale = max(1.0, float(np.max(np.abs(theirs[name]))))
        assert np.max(np.abs(ours[f"{identifier}.{name}"] - theirs[name])) < 1e-3 * scale, name


@pytest.mark.parametrize("options, says", [
    (["--solver", "rk5"], "argument --solver: invalid choice: 'rk5'"),
    (["--rtol", "0"], "argument --rtol: '0' is not allowed"),
    (["--rtol", "2"], "rtol = 2.0 is not allowed; it must be a number > 0 and < 1"),
    (["--atol", "-1e-9"], "argument --atol: '-1e-9' is not allowed"),
    (["--rk4-step", "nan"], "argument --rk4-step: 'nan' is not allowed")])
def test_a_solver_option_out_of_range_is_refused_in_one_line(me_oscillator_fmu, tmp_path, options, says):
    done = cli("simulate", me_oscillator_fmu.path, *options, "--out", tmp_path / "r.csv")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and says in lines[0], done.stderr
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("field, value, says", [
    ("solver", "'rk5'", "solver = 'rk5' is not known (did you mean 'rk4'?); choose one of cvode, dopri5, rk4, euler"),
    ("rtol", 0.0, "rtol = 0.0 is not allowed; it must be a number > 0 and < 1"),
    ("rk4_step", -1.0, "rk4_step = -1.0 is not allowed; it must be a finite number > 0")])
def test_simulation_config_checks_the_solver_options(field, value, says):
    config = SimulationConfig(stop_time=1.0, step=0.1, **{field: eval(str(value))})
    with pytest.raises(ValueError) as caught:
        config.steps()
    assert str(caught.value) == says


@pytest.mark.parametrize("block, says", [
    ("components:\n  m: {fmu: M.fmu, interface: model-exchnage}\nexperiment: {stop_time: 1, step: 0.01}\n",
     "sys.yaml: components.m.interface = 'model-exchnage' is not known; choose 'co-simulation' or 'model-exchange'"),
    ("components:\n  m: {fmu: M.fmu}\nexperiment: {stop_time: 1, step: 0.01, solver: RK4}\n",
     "sys.yaml: experiment.solver = 'RK4' is not known; choose 'cvode' or 'dopri5' or 'rk4' or 'euler'"),
    ("components:\n  m: {fmu: M.fmu}\nexperiment: {stop_time: 1, step: 0.01, rtol: 1.5}\n",
     "sys.yaml: experiment.rtol"),
    ("components:\n  m: {fmu: M.fmu}\nexperiment: {stop_time: 1, step: 0.01, rk4_stp: 0.1}\n",
     "sys.yaml: experiment: unknown key 'rk4_stp'")])
def test_a_system_file_key_with_a_typo_is_refused_in_one_line(me_oscillator_fmu, tmp_path, block, says):
    (tmp_path / "M.fmu").write_bytes(Path(me_oscillator_fmu.path).read_bytes())
    (tmp_path / "sys.yaml").write_text(block)
    done = cli("simulate", tmp_path / "sys.yaml", "--out", tmp_path / "r.csv")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and says in lines[0], done.stderr


def test_the_interface_a_component_asks_for_must_be_there(me_oscillator_fmu, controller_native_fmu, tmp_path):
    for fmu, interface, says in [(controller_native_fmu.path, "model-exchange", "has no model-exchange interface"),
                                 (me_oscillator_fmu.path, "co-simulation", "has no co-simulation interface")]:
        (tmp_path / "sys.yaml").write_text(f"components:\n  m: {{fmu: {fmu}, interface: {interface}}}\n"
                                           "experiment: {stop_time: 1, step: 0.01}\n")
        done = cli("simulate", tmp_path / "sys.yaml", "--out", tmp_path / "r.csv")
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and f"component 'm': interface = '{interface}'" in lines[0]
        assert says in lines[0], lines[0]


@pytest.mark.parametrize("kind, solver, says", [
    ("nan_derivative", "cvode", "NanDerivative: derivative der(x) is nan at t = 0.5 s"),
    ("nan_derivative", "rk4", "NanDerivative: derivative der(x) is nan at t = 0.5 s"),
    ("nan_event_indicator", "cvode", "NanEventIndicator: event indicator 0 is nan at t = 0.5 s"),
    ("nan_event_indicator", "rk4", "NanEventIndicator: event indicator 0 is nan at t = 0.5"),
    ("no_convergence", "cvode", "NoConvergence: event iteration did not converge in 100 fmi2NewDiscreteStates "
                                "passes at t = 0.5 s"),
    ("blow_up", "cvode", "BlowUp: the cvode solver could not take a step from t = 0.998 s toward 1.0 s: CVode: At t "
                         "= 0.99999")])
def test_a_failing_model_ends_the_run_with_its_rows_and_one_line(request, tmp_path, kind, solver, says):
    fmu = request.getfixturevalue(f"me_{kind}_fmu").path
    out = tmp_path / "r.csv"
    done = cli("simulate", fmu, "--solver", solver, "--stop-time", "2", "--step", "0.002", "--rk4-step", "0.001",
               "--out", out, "--quiet")
    failure = [line for line in done.stderr.splitlines() if "rows recorded before the failure" not in line]
    assert done.returncode == 1 and len(failure) == 1 and says in failure[0], done.stderr
    rows = read_csv(out)
    end = 1.0 if kind == "blow_up" else 0.5
    assert len(rows) >= 2 and rows["time"][-1] <= end and rows["time"][-1] >= end - 0.01  # the rows before it kept


def test_the_timeout_stops_an_me_run_and_names_the_component(me_oscillator_fmu):
    system = System(components=(Component("m", me_oscillator_fmu.path),))
    with pytest.raises(RunTimeout, match=r"component 'm' was stepping \(model exchange, rk4") as caught:
        simulate(system, SimulationConfig(stop_time=1e4, step=0.001, solver="rk4", record_every=1000, timeout=1.0,
                                          progress=False))
    assert 0 < len(caught.value.result) < 10_001


def test_sigint_stops_an_me_run_at_a_step_boundary_with_its_rows(me_oscillator_fmu, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out = tmp_path / "r.csv"
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "simulate", str(me_oscillator_fmu.path),
                                "--stop-time", "1e4", "--step", "0.001", "--output-interval", "1", "--out", str(out),
                                "--quiet"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(3.0)
        assert process.poll() is None, process.communicate()
        os.kill(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 130, err
    rows = read_csv(out)
    assert 1 <= len(rows) < 10_001 and np.all(np.diff(rows["time"]) > 0)


def test_info_shows_the_interfaces_states_and_event_indicators(me_bouncing_ball_fmu, plant_native_fmu):
    shown = cli("info", me_bouncing_ball_fmu.path)
    assert shown.returncode == 0 and ": FMI 2.0 ModelExchange\n" in shown.stdout
    assert "continuous states 2, event indicators 1" in shown.stdout
    both = cli("info", plant_native_fmu.path)
    assert both.returncode == 0 and ": FMI 2.0 CoSimulation, ModelExchange\n" in both.stdout
    assert "continuous states 4, event indicators 0" in both.stdout


def test_discard_retries_run_an_me_component(me_bouncing_ball_fmu):
    """A run that may roll back saves every component's state each step; the ME component's solver then restarts at
    every step (the saved point), so the run equals the plain run within CVode's error; rk4 and dopri5 (each span
    starts afresh from its state) bit for bit."""
    system = System(components=(Component("m", me_bouncing_ball_fmu.path),))
    for solver, tolerance in (("cvode", 1e-6), ("rk4", 0.0), ("dopri5", 0.0)):
        config = SimulationConfig(stop_time=2.0, step=0.004, progress=False, solver=solver, rtol=1e-10,
                                  rk4_step=0.001)
        plain, retried = simulate(system, config), simulate(system, replace(config, discard_retries=2))
        assert np.max(np.abs(plain["m.h"] - retried["m.h"])) <= tolerance and retried.events == []


def test_an_ssp_cannot_carry_the_model_exchange_choice_of_a_two_interface_fmu(plant_native_fmu, controller_native_fmu,
                                                                            me_oscillator_fmu, tmp_path):
    """SSP 1.0 cannot say which interface runs (readers take co-simulation): `phd-cosim ssp` refuses the choice in
    one line for an FMU with both, and writes an ME-only FMU's system (there is nothing to choose)."""
    (tmp_path / "both.yaml").write_text(
        f"components:\n  ctrl: {{fmu: {controller_native_fmu.path}}}\n"
        f"  plant: {{fmu: {plant_native_fmu.path}, interface: model-exchange}}\n"
        "connections:\n  - {from: plant.q_meas, to: ctrl.q}\n  - {from: ctrl.tau, to: plant.tau_cmd}\n"
        "experiment: {stop_time: 0.1, step: 0.001}\n")
    done = cli("ssp", tmp_path / "both.yaml", "--out", tmp_path / "both.ssp")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "component plant: interface = 'model-exchange' cannot be " \
        "written to an SSP" in lines[0], done.stderr
    assert not (tmp_path / "both.ssp").exists()
    (tmp_path / "me.yaml").write_text(f"components:\n  m: {{fmu: {me_oscillator_fmu.path}, interface: model-exchange}}\n"
                                      "experiment: {stop_time: 0.1, step: 0.001}\n")
    assert cli("ssp", tmp_path / "me.yaml", "--out", tmp_path / "me.ssp").returncode == 0
    assert cli("simulate", tmp_path / "me.ssp", "--out", tmp_path / "me.csv", "--quiet").returncode == 0


def test_the_python_api_takes_the_solver_from_the_config(me_oscillator_fmu):
    """cosim.simulate(file, SimulationConfig(solver=...)) integrates with that solver: RK4 in one 0.1 s substep per
    step errs far more than with 1 ms substeps or CVode at rtol 1e-10 (the closed form decides, not our rows)."""
    import cosim
    from tests.master.test_me_fmus_of_other_makers import oscillator

    def error(**options):
        r = cosim.simulate(str(me_oscillator_fmu.path), SimulationConfig(stop_time=1.0, step=0.1, **options))
        return float(np.max(np.abs(r["Oscillator.x"] - oscillator(r["time"])[0])))

    coarse, fine, cvode = error(solver="rk4"), error(solver="rk4", rk4_step=0.001), error(solver="cvode", rtol=1e-10)
    assert coarse > 1e-6 and max(fine, cvode) < 1e-7
