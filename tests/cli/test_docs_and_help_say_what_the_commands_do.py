"""docs/cli.md lists every subcommand of the parser (a new subcommand without docs fails here), `--help` says what
a command writes, the documented default-interval difference from fmpy holds (fmpy itself is the reference), and
FMUs of the kinds this master does not run are refused in one line that says what they are."""
import re
from pathlib import Path

import pytest

from cosim.cli.program import make_parser
from tests.support.cli_run import cli
from tests.support.unsupported_fmus import DESCRIPTIONS, write_unsupported_fmu

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "cli.md").read_text()


def subcommands() -> dict:
    parser = make_parser()
    (action,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return dict(action.choices)


def test_docs_cli_lists_and_describes_every_subcommand_and_no_other():
    names = set(subcommands())
    table = set(re.findall(r"^\| `([a-z-]+)` \|", DOC, flags=re.M))
    headings = {word for line in re.findall(r"^## (.+)$", DOC, flags=re.M) for word in re.split(r"\W+and\W+| ", line)}
    assert names - table == set(), f"missing from the table of docs/cli.md: {sorted(names - table)}"
    assert table - names == set(), f"in the table of docs/cli.md but not a subcommand: {sorted(table - names)}"
    assert names - headings == set(), f"no section in docs/cli.md: {sorted(names - headings)}"
    assert {"sweep", "check"} <= names  # the two the report found missing


def test_a_subcommand_the_docs_lack_would_be_found():
    """The check above can fail: a table without one of the parser's subcommands is caught."""
    table = set(re.findall(r"^\| `([a-z-]+)` \|", DOC.replace("| `check` |", "| check |"), flags=re.M))
    assert set(subcommands()) - table == {"check"}


def test_build_help_names_every_fmu_that_build_writes(tmp_path):
    done = cli("build", "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    written = sorted(p.name for p in tmp_path.glob("*.fmu"))
    assert len(written) == 3, written
    help_text = " ".join(cli("--help").stdout.split())
    build_help = re.search(r"build\s+(.*?) host-env", help_text)[1]
    assert all(name in build_help for name in written), (build_help, written)
    assert all(name in DOC.split("## build")[1].split("## ")[0] for name in written)


def test_the_default_output_interval_differs_from_fmpy_as_documented(tmp_path):
    """fmpy simulate doubles the DefaultExperiment's stepSize until the run has at most 1000 intervals; this master
    records every step. ArmPlant.fmu: stepSize 1 ms; 10 s: fmpy 16 ms (626 rows), here 10 000 steps (10 001 rows)."""
    import fmpy

    from cosim.fmus.plant_build import build_plant
    from cosim.formats.results import read_csv

    fmu = build_plant(tmp_path)
    assert fmpy.read_model_description(str(fmu)).defaultExperiment.stepSize == "0.001"
    theirs = fmpy.simulate_fmu(str(fmu), stop_time=10.0)
    assert len(theirs) == 626 and theirs["time"][1] == 0.016
    done = cli("simulate", fmu, "--stop-time", "10", "--out", tmp_path / "ours.csv", "--quiet")
    assert done.returncode == 0, done.stderr
    assert len(read_csv(tmp_path / "ours.csv")) == 10_001
    row = [line for line in DOC.splitlines() if line.startswith("| communication step and output interval")]
    assert row and "16 ms, 626 rows" in row[0] and "10 001 rows" in row[0], row


SAYS = {"fmi3_se": "is an FMI 3.0 scheduled-execution FMU (FMI 3.0 runs as co-simulation or model exchange)",
        "fmi3_me_clocked": "is an FMI 3.0 model-exchange FMU with the clock tick (this master integrates FMI 3.0 "
                           "model exchange without clocks)",
        "fmi1_cs": "is an FMI 1.0 co-simulation FMU",
        "fmi2_none": "is an FMI 2.0 FMU with neither a co-simulation nor a model-exchange interface"}


@pytest.mark.parametrize("kind", list(DESCRIPTIONS))
def test_an_fmu_of_an_unsupported_kind_is_refused_in_one_line_saying_what_it_is(tmp_path, kind):
    fmu = write_unsupported_fmu(kind, tmp_path)
    done = cli("simulate", fmu, "--stop-time", "1", "--step", "0.1", "--out", tmp_path / "r.csv")
    lines = done.stderr.splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert f"{fmu.name} {SAYS[kind]}; this master runs FMI 2.0 co-simulation and model-exchange FMUs, FMI 3.0 " \
           "co-simulation FMUs (no clocks, periodic or triggered input clocks, triggered output clocks) and FMI 3.0 " \
           "model-exchange FMUs without clocks" in lines[0], lines[0]
    assert "no binary" not in lines[0]
    assert not (tmp_path / "r.csv").exists()
    assert f"{fmu.name} {SAYS[kind]}" in DOC  # the documented message is the real one
    shown = cli("info", fmu)  # inspection still works: it reads the model description only
    assert shown.returncode == 0 and f"FMI {DESCRIPTIONS[kind][2].split('fmiVersion=')[1][1:4]}" in shown.stdout


def test_an_fmi2_co_simulation_fmu_passes_the_kind_check(tmp_path, plant_fmu):
    """The refusal is of the kind, not of any FMU: an FMI 2.0 co-simulation FMU runs."""
    done = cli("simulate", plant_fmu.path, "--stop-time", "0.01", "--out", tmp_path / "r.csv", "--quiet")
    assert done.returncode == 0, done.stderr


def documented_options(doc: str, command: str) -> set[str]:
    """The options docs/cli.md names in `command`'s section (its `## ` heading names the command)."""
    sections = re.split(r"^## ", doc, flags=re.M)[1:]
    text = " ".join(s for s in sections if command in re.split(r"\W+and\W+| ", s.splitlines()[0]))
    return set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", text))


def undocumented(doc: str) -> dict[str, list[str]]:
    """Per subcommand, the options of its parser (every spelling, aliases too) that its section does not name."""
    missing = {}
    for name, sub in subcommands().items():
        options = {o for a in sub._actions for o in a.option_strings if o.startswith("--") and o != "--help"}
        if options - documented_options(doc, name):
            missing[name] = sorted(options - documented_options(doc, name))
    return missing


def test_docs_cli_names_every_option_of_every_subcommand():
    assert undocumented(DOC) == {}, f"options missing from their command's section of docs/cli.md: {undocumented(DOC)}"


def test_an_option_the_docs_lack_would_be_found():
    """The check above can fail: the docs without `--timeout` lack it for simulate."""
    assert "--timeout" in undocumented(DOC.replace("--timeout", "--time-out")).get("simulate", [])
