"""Every example in docs/*.md and README.md runs as written: shell blocks through the CLI in a folder laid out like
the repository, YAML blocks read by the reader of their format (and system files simulated), Python blocks run,
`$ command` blocks print what the page shows. A block the page marks `<!-- not run: reason -->` is skipped."""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from tests.support.cli_run import make_project

ROOT = Path(__file__).resolve().parents[2]
PAGES = ["docs/cli.md", "docs/signals-file.md", "docs/system-file.md", "docs/scenario-file.md", "README.md"]
FENCE = re.compile(r"(?P<before>[^\n]*)\n(?P<indent> *)```(?P<lang>[\w-]*)\n(?P<body>.*?)\n(?P=indent)```", re.S)
SHELL = ("sh", "bash", "shell")


def blocks(text: str) -> list[tuple[str, str, bool]]:
    """(language, body, skipped) of each fenced block."""
    return [(m["lang"], textwrap.dedent(m["body"]), m["before"].strip().startswith("<!-- not run"))
            for m in FENCE.finditer(text)]


def command(line: str) -> list[str]:
    """A documented command line as argv: `phd-cosim` is this worktree's CLI, `python` this interpreter."""
    argv = shlex.split(line, comments=True)
    if argv and argv[0] == "phd-cosim":
        return [sys.executable, "-m", "cosim.cli", *argv[1:]]
    if argv and argv[0] in ("python", "python3"):
        return [sys.executable, *argv[1:]]
    raise AssertionError(f"a documented command that is neither phd-cosim nor python: {line!r}")


def run_shell(body: str, cwd: Path) -> int:
    count = 0
    for line in body.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        for part in line.split(" && "):
            done = subprocess.run(command(part), cwd=cwd, capture_output=True, text=True)
            assert done.returncode == 0, f"{part!r} exited {done.returncode}: {done.stderr.strip()}"
            count += 1
    return count


def run_prompt(body: str, cwd: Path) -> int:
    """A block of `$ command` lines, each followed by the output the page promises."""
    pieces = re.split(r"^\$ (.*)$", body, flags=re.M)[1:]
    for line, expected in zip(pieces[::2], pieces[1::2]):
        done = subprocess.run(command(line), cwd=cwd, capture_output=True, text=True)
        assert done.returncode == 0 and done.stdout.strip() == expected.strip(), (line, done.stdout, done.stderr)
    return len(pieces) // 2


def load_yaml(body: str, cwd: Path, n: int) -> str:
    """Read the block with the reader of its format; a system file is simulated too. Returns the format."""
    from cosim.cli.run_options import check_names
    from cosim.experiments.loader import load_scenario
    from cosim.formats.signals_file import read_signals_file
    from cosim.formats.system_file import read_system_file

    data = yaml.safe_load(body)
    path = cwd / "examples" / f"doc_block_{n}.yaml"  # beside the examples: FMU paths are ../build/fmu/...
    path.write_text(body)
    if "components" in data:
        system, _ = read_system_file(path)
        check_names(system)
        done = subprocess.run(command(f"phd-cosim simulate {path} --stop-time 0.1 --out {cwd}/doc_{n}.csv --quiet"),
                              cwd=cwd, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return "system"
    if "kind" in data:
        load_scenario(path)
        return "scenario"
    if set(data) <= {"signals", "record", "experiment"}:
        signals, _ = read_signals_file(path)
        assert signals
        return "signals"
    raise AssertionError(f"a YAML block that no reader of this project takes: {sorted(data)}")


def run_page(text: str, cwd: Path) -> dict:
    """Run every block of a page; returns how many of each kind ran."""
    counts = {"shell": 0, "prompt": 0, "python": 0, "yaml": 0, "skipped": 0}
    for n, (lang, body, skipped) in enumerate(blocks(text)):
        if skipped:
            counts["skipped"] += 1
        elif lang in SHELL:
            counts["shell"] += run_shell(body, cwd)
        elif lang == "" and body.lstrip().startswith("$ "):
            counts["prompt"] += run_prompt(body, cwd)
        elif lang == "yaml":
            load_yaml(body, cwd, n)
            counts["yaml"] += 1
        elif lang == "python":
            done = subprocess.run([sys.executable, "-c", body], cwd=cwd, capture_output=True, text=True)
            assert done.returncode == 0, f"python block exited {done.returncode}: {done.stderr.strip()}"
            counts["python"] += 1
    return counts


@pytest.fixture(scope="module")
def project(tmp_path_factory, controller_fmu, plant_fmu):
    return make_project(tmp_path_factory.mktemp("docs"), controller_fmu.path, plant_fmu.path)


@pytest.mark.slow
def test_every_example_of_the_docs_runs(project):
    ran = {page: run_page((ROOT / page).read_text(), project) for page in PAGES}  # in order: cli.md first
    cli = ran["docs/cli.md"]
    assert cli["shell"] >= 19 and cli["prompt"] == 1 and cli["skipped"] == 3  # not run: paper, sweep, check
    assert ran["docs/signals-file.md"]["yaml"] == 2 and ran["docs/system-file.md"]["yaml"] == 1
    assert ran["docs/scenario-file.md"]["yaml"] == 4
    assert ran["README.md"]["prompt"] == 1 and ran["README.md"]["python"] >= 2 and ran["README.md"]["shell"] >= 2
    assert ran["README.md"]["yaml"] == 2  # the signals file and the sweep file
    assert ran["README.md"]["skipped"] >= 2  # at least the install and the whole test suite


@pytest.mark.parametrize("page,message", [
    ("```sh\nphd-cosim simulate examples/nope.yaml\n```\n", "exited 2"),
    ("```sh\nphd-cosim simulate examples/standard_loop.yaml --stop-tme 1\n```\n", "exited 2"),
    ("```yaml\ncomponents:\n  ctrl: {fmu: ../build/fmu/PHDController.fmu, strat: {}}\n```\n", "unknown key 'strat'"),
    ("```yaml\nkind: step\nname: x\n```\n", "needs the keys"),
    ("```yaml\nsignal:\n  ctrl.q_des: {kind: step, time: 0, after: 1}\n```\n", "no reader"),
    ("```\n$ phd-cosim match --k-pd 1000 --b-pd 89.44 --inertia 50\nPHD beta = 0.99\n```\n", "match"),
    ("```python\nraise SystemExit(3)\n```\n", "python block exited 3"),
    ("- item\n\n  ```sh\n  phd-cosim info examples/missing.yaml\n  ```\n", "exited 2"),  # indented in a list
])
def test_a_broken_example_fails_the_check(project, page, message):
    with pytest.raises((AssertionError, ValueError), match=re.escape(message)):
        run_page("text\n" + page, project)
