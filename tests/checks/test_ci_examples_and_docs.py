"""What a user copies works: docs/ci.md's GitHub Actions workflow and its check command, run on examples/ci/ with a
plant FMU built here with plain `pythonfmu build` and coupled to PHDController.fmu in an SSP; with `--host all`
that SSP (its step carried by SignalSource.fmu) gives the same response in ecos and libcosim as in the master."""
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from lxml import etree

from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import write_ssp

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]
SUPPORT = Path(__file__).resolve().parents[1] / "support"


def workflow() -> dict:
    text = (ROOT / "docs" / "ci.md").read_text()
    block = re.search(r"```yaml\n(name: scenario checks\n.*?)```", text, re.S).group(1)
    return yaml.safe_load(block)


@pytest.fixture(scope="module")
def project(tmp_path_factory, controller_fmu):
    """A user's repository: scenarios/ = examples/ci/ with my_loop.ssp made from a plain pythonfmu plant."""
    root = tmp_path_factory.mktemp("user_repo")
    shutil.copytree(ROOT / "examples" / "ci", root / "scenarios")
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(SUPPORT / "fmus" / "user_plant.py"), "-d",
                    str(root)], check=True,
                   capture_output=True)
    system = standard_closed_loop(controller_fmu.path, root / "UserPlant.fmu", ctrl={"law": 1})
    write_ssp(system, root / "scenarios" / "my_loop.ssp", name="my_loop")
    return root


def test_the_workflow_is_valid_and_runs_check_with_junit_and_the_step_summary():
    jobs = workflow()["jobs"]
    steps = jobs["check"]["steps"]
    commands = [s.get("run", "") for s in steps]
    assert any("pip install" in c for c in commands)
    check = next(c for c in commands if c.startswith("phd-cosim check"))
    assert 'phd-cosim check scenarios/ --junit report.xml --markdown "$GITHUB_STEP_SUMMARY"' in check
    upload = next(s for s in steps if s.get("uses", "").startswith("actions/upload-artifact"))
    assert upload["if"] == "always()" and "report.xml" in upload["with"]["path"]


def test_the_workflows_check_command_passes_on_the_examples(project):
    check = next(s["run"] for s in workflow()["jobs"]["check"]["steps"] if s.get("run", "").startswith("phd-cosim"))
    summary = project / "step_summary.md"
    argv = shlex.split(check.replace("$GITHUB_STEP_SUMMARY", str(summary)))
    run = subprocess.run([sys.executable, "-m", "cosim.cli", *argv[1:]], cwd=project, capture_output=True,
                         text=True, timeout=900, env={**os.environ, "GITHUB_STEP_SUMMARY": str(summary)})
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr
    root = etree.parse(str(project / "report.xml")).getroot()
    assert int(root.get("tests")) > 20 and root.get("failures") == "0"
    assert {s.get("name") for s in root.findall("testsuite")} == {"my joint", "my plant"}
    assert "| my plant | response | master | settles" in summary.read_text()
    assert any((project / "figures").glob("*.png"))


@pytest.mark.hosts
def test_the_users_ssp_gives_the_same_response_in_every_host(project):
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "check", "scenarios/my_plant_in_ssp.yaml", "--host",
                          "all", "--json", "v.json"], cwd=project, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout + run.stderr
    verdicts = json.loads((project / "v.json").read_text())["verdicts"]
    agree = {v["host"]: v["value"] for v in verdicts if v["rule"] == "hosts_agree"}
    assert set(agree) == {"ecos", "libcosim"} and max(agree.values()) < 1e-9, agree
    settled = sorted(v["host"] for v in verdicts if v["rule"] == "stable")
    assert settled == ["ecos", "libcosim", "master"]


@pytest.mark.parametrize("edit,message", [
    (lambda s: s.replace("response:", "respons:"), "a system scenario needs the keys ['response']"),
    (lambda s: s.replace("ssp: my_loop.ssp", "ssp: missing.ssp"), "ssp: 'missing.ssp': no such file"),
    (lambda s: s.replace("{variable: plant.q,", "{variabel: plant.q,"), "response.variabel"),
    (lambda s: s.replace("metric: settling_time_s", "metric: setling_time_s"), "did you mean 'settling_time_s'?"),
    (lambda s: s.replace("ctrl.k: 60.0", "ctrl.kk: 60.0"), "component 'ctrl' has no variable 'kk'"),
    (lambda s: s.replace("ssp: my_loop.ssp", "ssp: ../my_loop.ssp"), "leads outside the scenario's folder"),
])
def test_typos_in_a_system_scenario_exit_2_in_one_line(project, tmp_path, edit, message):
    shutil.copy(project / "scenarios" / "my_loop.ssp", tmp_path)
    path = tmp_path / "s.yaml"
    path.write_text(edit((project / "scenarios" / "my_plant_in_ssp.yaml").read_text()))
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "check", str(path)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 2 and message in run.stderr and str(path) in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and run.stdout == ""
