"""`phd-cosim check --host all`: the T.1 step scenario runs in the master, and exported as SSP in ecos and libcosim;
every run gets one verdict per host, and ecos and libcosim agree with the master's Jacobi run within 1e-9. The
hosts' overshoots are Jacobi ones (checked against a Jacobi run of the master made here), not the master's
Gauss-Seidel values passed through."""
import json
import subprocess
import sys
from collections import defaultdict

import pytest
import yaml

from cosim.analysis import step_metrics
from cosim.master.execution import SimulationConfig, simulate
from cosim.experiments.loader import DATA
from cosim.experiments.step import controllers, step_system

pytestmark = [pytest.mark.slow, pytest.mark.hosts]


@pytest.fixture(scope="module")
def t1(tmp_path_factory):
    """T.1 of the bundled file (its gains and inertias), on a 1 ms step for 3 s to keep ecos's share short."""
    folder = tmp_path_factory.mktemp("hosts")
    scenario = yaml.safe_load((DATA / "t1_t3_steps.yaml").read_text())
    scenario["cases"] = [{k: v for k, v in scenario["cases"][0].items() if k != "expect"}]
    scenario["simulation"] = {"step": 0.001, "stop_time": 3.0, "algorithm": "gauss-seidel"}
    scenario["expect"] = [{"name": "overshoot is eq. (6) or (11)", "metric": "overshoot_pct", "near": "predicted",
                           "tol": 2.0},
                          {"name": "hosts agree", "hosts_agree": 1e-9}]
    path = folder / "t1.yaml"
    path.write_text(yaml.safe_dump(scenario))
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "check", str(path), "--host", "all", "--json",
                          str(folder / "v.json")], capture_output=True, text=True, timeout=900)
    return scenario, run, json.loads((folder / "v.json").read_text())["verdicts"]


def test_every_run_gets_one_verdict_per_host(t1):
    scenario, run, verdicts = t1
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr
    hosts = defaultdict(list)
    for v in verdicts:
        if v["rule"] == "near":
            hosts[v["run"]].append(v["host"])
    assert len(hosts) == 6 and all(sorted(h) == ["ecos", "libcosim", "master"] for h in hosts.values()), hosts
    assert all(v["status"] == "PASS" for v in verdicts)


def test_ecos_and_libcosim_agree_with_the_master_on_jacobi_steps(t1):
    agreement = [v for v in t1[2] if v["rule"] == "hosts_agree"]
    assert sorted(v["host"] for v in agreement) == ["ecos"] * 6 + ["libcosim"] * 6
    assert all(v["value"] < 1e-9 for v in agreement), agreement


def test_the_hosts_overshoots_are_the_masters_jacobi_ones(t1, controller_fmu, plant_fmu):
    scenario, _, verdicts = t1
    ecos = {v["run"]: v["value"] for v in verdicts if v["rule"] == "near" and v["host"] == "ecos"}
    master = {v["run"]: v["value"] for v in verdicts if v["rule"] == "near" and v["host"] == "master"}
    params = controllers(scenario["cases"][0], scenario["nominal_inertia"])["PHD"]
    system = step_system({"controller": controller_fmu.path, "plant": plant_fmu.path}, scenario, params, 15.0)
    r = simulate(system, SimulationConfig(stop_time=3.0, step=0.001, algorithm="jacobi"))
    jacobi = step_metrics(r["time"], r["plant.q"], 1.0).overshoot_pct
    assert ecos["T.1/PHD/15"] == pytest.approx(jacobi, abs=1e-9)
    assert abs(master["T.1/PHD/15"] - jacobi) > 1e-3  # Gauss-Seidel differs: the comparison is not vacuous
