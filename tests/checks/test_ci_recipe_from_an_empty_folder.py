"""docs/ci.md's recipe, followed command by command in an empty folder with the project's ArmPlant.fmu as "your
plant", goes green; its files are those of examples/ci/; `phd-cosim check examples/ci` is green as shipped, and the
shipped SSP holds what a fresh build gives. `check DIR` passes over the signals and system files beside the
scenarios, and nothing else."""
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml
from lxml import etree

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]
FENCE = re.compile(r"(?P<before>[^\n]*)\n\n?```(?P<lang>\w*)\n(?P<body>.*?)\n```", re.S)


def recipe() -> list[tuple[str, str, str | None]]:
    """(language, body, file it is written to) of each block of the recipe section, in order."""
    text = (ROOT / "docs" / "ci.md").read_text()
    section = text[text.index("## From an empty folder"):]
    section = section[:section.index("\n## ", 3)]
    out = []
    for m in FENCE.finditer(section):
        target = re.match(r"<!-- file: (\S+) -->", m["before"].strip())
        out.append((m["lang"], m["body"], target.group(1) if target else None))
    return out


def cli(argv, cwd, timeout=600):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *argv], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "PYTHONPATH": str(ROOT)})


def follow(folder: Path) -> list[subprocess.CompletedProcess]:
    """Every command and file of the recipe, in the page's order; returns the runs of phd-cosim."""
    runs = []
    for lang, body, target in recipe():
        if target:
            (folder / target).parent.mkdir(parents=True, exist_ok=True)
            (folder / target).write_text(body + "\n")
            continue
        assert lang == "sh", (lang, body)
        for line in body.splitlines():
            argv = shlex.split(line, comments=True)
            if argv[0] == "cp":
                shutil.copyfile(folder / argv[1], folder / argv[2])
                continue
            assert argv[0] == "phd-cosim", line
            runs.append(cli(argv[1:], folder))
            assert runs[-1].returncode == 0, (line, runs[-1].stdout[-3000:], runs[-1].stderr)
    return runs


@pytest.fixture(scope="module")
def followed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("empty")
    return folder, follow(folder)


def test_the_recipe_goes_green_in_an_empty_folder(followed):
    folder, runs = followed
    assert sorted(p.name for p in folder.iterdir()) == ["MyPlant.fmu", "fmus", "report.xml", "scenarios",
                                                          "system.yaml"]
    root = etree.parse(str(folder / "report.xml")).getroot()
    assert (root.get("tests"), root.get("failures"), root.get("skipped")) == ("6", "0", "1")  # hosts_agree: 1 host
    assert "5 passed, 0 failed, 1 skipped" in runs[-1].stdout


def test_the_recipes_files_are_the_shipped_examples():
    files = {target: yaml.safe_load(body) for _, body, target in recipe() if target}
    assert files["system.yaml"] == yaml.safe_load((ROOT / "examples/ci/system.yaml").read_text())
    shipped = yaml.safe_load((ROOT / "examples/ci/my_plant_in_ssp.yaml").read_text())
    shipped.pop("description")
    assert files["scenarios/my_plant_in_ssp.yaml"] == shipped


def test_a_bound_the_plant_misses_fails_the_recipe(followed):
    """Not vacuous: ArmPlant overshoots 29.9 %, so a 25 % requirement fails (exit 1)."""
    folder, _ = followed
    scenario = folder / "scenarios" / "my_plant_in_ssp.yaml"
    strict = folder / "strict" / "my_plant_in_ssp.yaml"
    strict.parent.mkdir()
    shutil.copy(folder / "scenarios" / "my_loop.ssp", strict.parent)
    strict.write_text(scenario.read_text().replace("max: 40.0}", "max: 25.0}"))
    run = cli(["check", str(strict.parent)], folder)
    assert run.returncode == 1 and "overshoot below 40 %" in run.stdout and "FAIL" in run.stdout, run.stdout


def test_signals_and_system_files_beside_scenarios_are_passed_over_and_nothing_else(followed, tmp_path):
    folder, _ = followed
    shutil.copytree(folder / "scenarios", tmp_path / "scenarios")
    shutil.copy(folder / "system.yaml", tmp_path / "scenarios" / "system.yaml")
    (tmp_path / "scenarios" / "my_loop.signals.yaml").write_text("record: [plant.q]\nexperiment: {step: 0.001}\n")
    run = cli(["check", "scenarios", "-k", "settles within"], tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "note: scenarios/my_loop.signals.yaml: skipped, a signals file (not a scenario)" in run.stdout
    assert "note: scenarios/system.yaml: skipped, a system file (not a scenario)" in run.stdout
    (tmp_path / "scenarios" / "typo.yaml").write_text("name: x\nkidn: system\n")
    run = cli(["check", "scenarios"], tmp_path)
    assert run.returncode == 2 and "typo.yaml: kind = None is not known" in run.stderr, run.stderr
    run = cli(["check", "scenarios/my_loop.signals.yaml"], tmp_path)  # named on its own: read as a scenario
    assert run.returncode == 2 and "kind = None is not known" in run.stderr, run.stderr


def test_check_examples_ci_is_green_as_shipped():
    run = cli(["check", "examples/ci"], ROOT, timeout=900)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr
    assert "0 failed" in run.stdout and "note: examples/ci/system.yaml: skipped, a system file" in run.stdout


def _masked(xml: bytes) -> bytes:
    return re.sub(rb'(guid|generationDateAndTime)="[^"]*"', rb'\1=""', xml)


def test_the_shipped_ssp_holds_what_a_fresh_build_gives(tmp_path):
    """The FMUs inside examples/ci/my_loop.ssp are those of this source tree (up to their GUIDs and build times):
    after changing an FMU's sources, run `python tools/make_ci_example_ssp.py`."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from make_ci_example_ssp import make
    finally:
        sys.path.remove(str(ROOT / "tools"))
    fresh = make(tmp_path / "fresh.ssp")
    with zipfile.ZipFile(ROOT / "examples/ci/my_loop.ssp") as shipped, zipfile.ZipFile(fresh) as built:
        assert shipped.namelist() == built.namelist()
        for name in shipped.namelist():
            a, b = shipped.read(name), built.read(name)
            if not name.endswith(".fmu"):
                assert _masked(a) == _masked(b), name
                continue
            with zipfile.ZipFile(io.BytesIO(a)) as fa, zipfile.ZipFile(io.BytesIO(b)) as fb:
                assert fa.namelist() == fb.namelist(), name
                for member in fa.namelist():
                    assert _masked(fa.read(member)) == _masked(fb.read(member)), f"{name}: {member} changed: run " \
                                                                                  "python tools/make_ci_example_ssp.py"
