"""`phd-cosim check --host all --fmi 3 | 3-clocked`: the FMI 3.0 twins run in every host that loads them, and a
host that cannot run one is skipped with one line naming the host, the FMU and why, before it loads anything.

- `--fmi 3` (PHDController_fmi3 + ArmPlant_fmi3): the master's and ecos's verdicts are the `--fmi 2` verdicts bit
  for bit (every value); libcosim is skipped (no FMI 3.0).
- `--fmi 3-clocked` (PHDController_clocked, its period at the step): the master's verdicts are `--fmi 2`'s bit for
  bit; ecos (eventModeUsed = false, no clocks) and libcosim are skipped.
- must fail: a bound the run misses fails in the master and in ecos on the FMI 3.0 twins (the verdicts are not
  passed through), and a check where every host is skipped exits 3, not 0.
- why the refusals are before loading: libcosimpy's add_local_slave of an FMI 3.0 FMU and ecospy's init of the
  clocked controller kill the process (SIGSEGV), shown in child processes.
- the other hosts of README's table: fmpy.simulate_fmu loads the clocked controller only with use_event_mode and
  never ticks it (its inputs, set outside a tick, are refused); fmu_manipulation_toolbox containers of the plain FMI 3.0 controller give the FMI 2.0 controller's
  container bit for bit, and cannot expose the clocked controller's ports.
"""
from __future__ import annotations

import json
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml
from fmpy import simulate_fmu

from tests.support.cli_run import cli
from tests.support.fmi3_fixtures import controller_clocked_fmu, controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401

pytestmark = [pytest.mark.gcc, pytest.mark.hosts, pytest.mark.slow]

SCENARIO = {
    "name": "T.1 short", "kind": "step", "nominal_inertia": 50.0, "inertias": [15.0, 300.0], "target": 1.0,
    "simulation": {"step": 0.001, "stop_time": 2.0, "algorithm": "gauss-seidel"},
    "plant": {"sea_wn": 0.0, "sea_delay": 0.0}, "controller": {},
    "cases": [{"name": "T.1", "pd": {"k": 1000.0, "b": 89.44}, "phd": {"match_pd": True, "delta": 0.003, "nu": 0.001},
               "expect": [
                   {"name": "PHD overshoot is eq. (6)", "metric": "overshoot_pct", "where": {"controller": "PHD"},
                    "near": "predicted", "tol": 2.0},
                   {"name": "PHD overshoot is inertia invariant", "metric": "overshoot_pct",
                    "where": {"controller": "PHD"}, "spread": {"max": 1.5}},
                   {"name": "hosts agree", "hosts_agree": 1e-9}]}],
}


def _check(folder, fmi: str, scenario: dict = SCENARIO, host: str = "all"):
    path = folder / f"t1_{fmi}_{host}.yaml"
    path.write_text(yaml.safe_dump(scenario))
    report = folder / f"v_{fmi}_{host}.json"
    done = subprocess.run([sys.executable, "-m", "cosim.cli", "check", str(path), "--host", host, "--fmi", fmi,
                           "--json", str(report)], capture_output=True, text=True, timeout=600)
    verdicts = json.loads(report.read_text())["verdicts"] if report.exists() else []
    return done, {(v["run"], v["host"], v["name"]): v for v in verdicts}


@pytest.fixture(scope="module")
def checks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmi3_hosts")
    return {fmi: _check(folder, fmi) for fmi in ("2", "3", "3-clocked")}


def test_the_plain_fmi3_twins_give_the_fmi2_verdicts_bit_for_bit_in_every_host_that_loads_them(checks):
    (done2, fmi2), (done3, fmi3) = checks["2"], checks["3"]
    assert done2.returncode == 0 and done3.returncode == 0, done3.stdout[-2000:] + done3.stderr
    ran = [key for key, v in fmi3.items() if v["host"] in ("master", "ecos")]
    assert len(ran) == 2 + 1 + 2 + 1 + 4  # near x2 and spread in each host, hosts_agree x4 in ecos
    for key in ran:
        assert fmi3[key]["status"] == "PASS" and fmi3[key]["value"] == fmi2[key]["value"], key
    assert {v["host"] for v in fmi2.values() if v["status"] == "PASS"} == {"master", "ecos", "libcosim"}


def test_libcosim_is_skipped_on_fmi3_with_one_line_naming_the_fmu(checks):
    done, fmi3 = checks["3"]
    skipped = [v for v in fmi3.values() if v["host"] == "libcosim"]
    assert len(skipped) == 2 + 1 + 4 and all(v["status"] == "SKIP" for v in skipped)
    line = ("host libcosim skipped: PHDController_fmi3.fmu (component ctrl) is an FMI 3.0 FMU; libcosim "
            "(libcosimpy) runs FMI 1.0 and 2.0 only")
    assert all(v["message"].startswith(line) for v in skipped)
    assert [n for n in done.stdout.splitlines() if n.startswith("note: host libcosim skipped")] == \
        ["note: " + skipped[0]["message"]]


def test_the_clocked_controller_gives_the_fmi2_verdicts_in_the_master_and_is_skipped_elsewhere(checks):
    (_, fmi2), (done, clocked) = checks["2"], checks["3-clocked"]
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr
    master = [key for key, v in clocked.items() if v["host"] == "master"]
    assert len(master) == 3
    assert all(clocked[k]["status"] == "PASS" and clocked[k]["value"] == fmi2[k]["value"] for k in master)
    others = [v for v in clocked.values() if v["host"] != "master"]
    assert len(others) == 2 * 7 and all(v["status"] == "SKIP" for v in others)
    ecos = {v["message"] for v in others if v["host"] == "ecos"}
    assert len(ecos) == 1 and next(iter(ecos)).startswith(
        "host ecos skipped: PHDController_clocked.fmu (component ctrl) is a clocked FMI 3.0 FMU (clock sample); "
        "ecos instantiates FMI 3.0 co-simulation with eventModeUsed = false")


def test_a_bound_the_run_misses_fails_in_each_host_that_runs_the_fmi3_twins(tmp_path):
    """Must fail: eq. (6) to 1e-6 points is missed by every run (Gauss-Seidel, ecos's Jacobi)."""
    scenario = json.loads(json.dumps(SCENARIO))
    scenario["cases"][0]["expect"] = [{"name": "too tight", "metric": "overshoot_pct",
                                       "where": {"controller": "PHD"}, "near": "predicted", "tol": 1e-6}]
    done, verdicts = _check(tmp_path, "3", scenario)
    assert done.returncode == 1, done.stdout[-2000:] + done.stderr
    status = {(v["host"], v["status"]) for v in verdicts.values()}
    assert status == {("master", "FAIL"), ("ecos", "FAIL"), ("libcosim", "SKIP")}


def test_a_check_whose_hosts_are_all_skipped_exits_3(tmp_path):
    done, verdicts = _check(tmp_path, "3-clocked", host="ecos")
    assert done.returncode == 3, done.stdout[-2000:] + done.stderr
    assert verdicts and all(v["status"] == "SKIP" for v in verdicts.values())
    assert "nothing was checked" in done.stderr


def test_clocked_runs_only_step_and_system_scenarios(tmp_path):
    from cosim.experiments.loader import DATA

    done = cli("check", DATA / "f1_frequency.yaml", "--fmi", "3-clocked")
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "--fmi 3-clocked runs step scenarios" in done.stderr and "frequency scenario" in done.stderr


LIBCOSIM_LOAD = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
execution = CosimExecution.from_step_size(step_size=1000000)
execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=sys.argv[1], instance_name="x"))
execution.step(3)
print("ran")
"""

ECOS_INIT = """
import sys
from cosim.checks import hosts
from cosim.experiments.step import step_system
system = step_system({"controller": sys.argv[1], "plant": sys.argv[2]}, {"target": 1.0}, {"k": 81.81}, 15.0)
hosts._ecos(system, 0.01, 0.001, 10, ("plant.q",))
print("ran")
"""


def _child(code: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, timeout=120)


def test_libcosim_crashes_on_an_fmi3_fmu_and_runs_its_fmi2_twin(controller_fmi3_fmu, controller_native_fmu):
    """Why libcosim is refused before loading: a child process dies of SIGSEGV; the FMI 2.0 twin runs (the
    recipe is right)."""
    assert _child(LIBCOSIM_LOAD, controller_fmi3_fmu.path).returncode == -signal.SIGSEGV
    fine = _child(LIBCOSIM_LOAD, controller_native_fmu.path)
    assert fine.returncode == 0 and "ran" in fine.stdout, fine.stderr[-2000:]


def test_ecos_crashes_on_the_clocked_controller_and_runs_the_plain_one(controller_clocked_fmu, controller_fmi3_fmu,
                                                                         plant_fmi3_fmu):
    """Why ecos is refused the clocked controller before loading: ecos instantiates it with eventModeUsed = false,
    which it refuses (NULL), and then calls it with the NULL instance: SIGSEGV."""
    assert _child(ECOS_INIT, controller_clocked_fmu.path, plant_fmi3_fmu.path).returncode == -signal.SIGSEGV
    fine = _child(ECOS_INIT, controller_fmi3_fmu.path, plant_fmi3_fmu.path)
    assert fine.returncode == 0 and "ran" in fine.stdout, fine.stderr[-2000:]


def _moving_inputs():
    t = np.linspace(0.0, 0.1, 11)
    table = np.zeros(len(t), dtype=[("time", float), ("q_des", float), ("q", float)])
    table["time"], table["q_des"], table["q"] = t, 1.0, 0.5 * np.sin(30 * t)
    return table


def test_fmpy_loads_the_clocked_controller_only_in_event_mode_and_never_ticks_it(controller_clocked_fmu,
                                                                                  controller_fmi3_fmu):
    """Without use_event_mode the FMU refuses eventModeUsed = false; with it fmpy runs it but never sets the clock:
    the torque of initialization is held for ever, and fmpy's inputs (set in Step Mode, outside any tick) are
    refused, where the same inputs move the plain controller's torque."""
    with pytest.raises(Exception, match="Failed to instantiate"):
        simulate_fmu(str(controller_clocked_fmu.path), stop_time=0.1, output_interval=0.01)
    held = simulate_fmu(str(controller_clocked_fmu.path), stop_time=0.1, output_interval=0.01,
                        start_values={"q_des": 1.0}, use_event_mode=True)
    assert len(held) == 11 and np.ptp(held["tau"]) == 0.0 and held["tau"][0] != 0.0
    with pytest.raises(Exception, match="fmi3SetFloat64 failed"):
        simulate_fmu(str(controller_clocked_fmu.path), stop_time=0.1, output_interval=0.01,
                     input=_moving_inputs(), use_event_mode=True)
    plain = simulate_fmu(str(controller_fmi3_fmu.path), stop_time=0.1, output_interval=0.01, input=_moving_inputs())
    assert np.ptp(plain["tau"]) > 1.0


def _container(folder, controller, plant, fmi: str):
    import shutil

    for fmu in (controller, plant):
        shutil.copy(fmu, folder / fmu.name)
    c, p = controller.name, plant.name
    name = f"{controller.stem}_{fmi}"
    (folder / f"{name}.csv").write_text(
        "rule;from_fmu;from_port;to_fmu;to_port\n"
        f"FMU;{c};;;\nFMU;{p};;;\nLINK;{c};tau;{p};tau_cmd\nLINK;{p};q_meas;{c};q\nLINK;{p};qd_meas;{c};qd\n"
        f"OUTPUT;{p};q;;q\nOUTPUT;{c};tau;;tau\n")
    done = subprocess.run(["fmucontainer", "-container", f"{name}.csv:0.001", "-fmi", fmi, "-fmu-directory", "."],
                          cwd=folder, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return folder / f"{name}.fmu", done.stdout + done.stderr


def test_containers_of_the_plain_fmi3_twins_are_the_fmi2_twins_bit_for_bit(
        tmp_path, controller_fmi3_fmu, controller_native_fmu, plant_fmi3_fmu, plant_native_fmu):
    """FMI 3.0 containers of: both FMI 3.0 twins, the FMI 2.0 controller with the FMI 3.0 plant, both FMI 2.0
    twins: the same q and tau, bit for bit."""
    runs = []
    pairs = ((controller_fmi3_fmu, plant_fmi3_fmu), (controller_native_fmu, plant_fmi3_fmu),
             (controller_native_fmu, plant_native_fmu))
    for i, (controller, plant) in enumerate(pairs):
        folder = tmp_path / str(i)
        folder.mkdir()
        fmu, _ = _container(folder, controller.path, plant.path, "3")
        runs.append(simulate_fmu(str(fmu), stop_time=0.2, output_interval=0.001, start_values={"q_des": 1.0}))
    assert len(runs[0]) == 201 and runs[0]["q"][-1] > 1.0  # the arm moved
    for other in runs[1:]:
        assert runs[0]["q"].tobytes() == other["q"].tobytes() and runs[0]["tau"].tobytes() == other["tau"].tobytes()


def test_a_container_cannot_expose_the_clocked_controllers_ports(tmp_path, controller_clocked_fmu, plant_fmi3_fmu):
    fmu, log = _container(tmp_path, controller_clocked_fmu.path, plant_fmi3_fmu.path, "3")
    assert "Cannot expose clocked output: Port PHDController_clocked.fmu/tau" in log
    run = simulate_fmu(str(fmu), stop_time=0.2, output_interval=0.001,
                       start_values={"q_des": 1.0})
    assert np.ptp(run["tau"]) == 0.0 and np.all(run["q"] == 0.0)  # no tick, and the torque never reaches the arm
