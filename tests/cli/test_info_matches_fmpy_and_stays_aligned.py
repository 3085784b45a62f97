"""`phd-cosim info`: the counts `fmpy info` shows, value references, Booleans as FMI spells them, and columns
that stay aligned however long a name is. The FMU is a model description written here (info reads no binary):
two continuous states (<Derivatives>), three event indicators, a 120-character name, Boolean parameters."""
from __future__ import annotations

import json
import re
import subprocess
import sys
import zipfile

import pytest

from tests.support.cli_run import cli

LONG = "a" * 60 + "_" + "b" * 59  # 120 characters
assert len(LONG) == 120

DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Counted" guid="{{0d5b7a8e-1c2f-4a3b-9e6d-7f8a9b0c1d2e}}"
                     numberOfEventIndicators="3" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Counted"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="local" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="local" variability="continuous" initial="exact"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous"><Real derivative="3"/></ScalarVariable>
    <ScalarVariable name="{LONG}" valueReference="4" causality="output" variability="continuous" description="the long one"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="enabled" valueReference="0" causality="parameter" variability="fixed"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="armed" valueReference="1" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="7" causality="parameter" variability="fixed"><Integer start="-3" min="-5" max="5"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="5"/></Outputs>
    <Derivatives><Unknown index="2"/><Unknown index="4"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
"""


@pytest.fixture(scope="module")
def counted(tmp_path_factory):
    path = tmp_path_factory.mktemp("info") / "Counted.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", DESCRIPTION)
    return path


def fmpy_info_counts(path) -> dict:
    """The counts `fmpy info` prints (its own command, in its own process)."""
    text = subprocess.run([sys.executable, "-m", "fmpy", "info", str(path)], capture_output=True, text=True,
                          check=True, timeout=120).stdout
    return {key: int(re.search(rf"^\s*{key}\s+(\d+)\s*$", text, re.M).group(1))
            for key in ("Continuous States", "Event Indicators", "Variables")}


def test_the_counts_match_fmpy_info_and_the_description(counted):
    theirs = fmpy_info_counts(counted)
    assert theirs == {"Continuous States": 2, "Event Indicators": 3, "Variables": 8}  # the XML above
    info = json.loads(cli("info", counted, "--json").stdout)
    assert (info["numberOfContinuousStates"], info["numberOfEventIndicators"], len(info["variables"])) == (2, 3, 8)
    assert "continuous states 2, event indicators 3, variables 8" in cli("info", counted).stdout


def test_the_counts_of_a_co_simulation_fmu_match_fmpy(stair_fmu):
    info = json.loads(cli("info", stair_fmu.path, "--json").stdout)
    theirs = fmpy_info_counts(stair_fmu.path)
    assert (info["numberOfContinuousStates"], info["numberOfEventIndicators"], len(info["variables"])) == \
        (theirs["Continuous States"], theirs["Event Indicators"], theirs["Variables"]) == (0, 0, 7)


def table(text: str) -> tuple[str, list[str]]:
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("variable "))
    return lines[start], lines[start + 1:]


def test_columns_stay_aligned_with_a_120_character_name(counted):
    """A name over COLUMN_MAX (60) columns is whole on a line of its own above its row and cut with '…' in the
    row: the columns stay as wide as the other names need, not 120 characters."""
    run = cli("info", counted)
    assert run.returncode == 0, run.stderr
    header, lines = table(run.stdout)
    info = json.loads(cli("info", counted, "--json").stdout)
    assert info["variables"][4]["name"] == LONG and len(LONG) > 60  # --json keeps the whole name
    assert lines[4] == "  " + LONG  # the whole name on its own line, above its row
    rows = lines[:4] + lines[5:]
    assert len(rows) == len(info["variables"]) == 8
    starts = {word: header.index(word) for word in ("causality", "variability", "type", "unit")}
    assert starts["causality"] < 2 + 60  # the name column is bounded
    vr_end = header.index(" vr") + 3
    width = max(len(n) for n in ["variable", *(v["name"] for v in info["variables"])] if len(n) <= 60)
    for row, v in zip(rows, info["variables"]):
        shown = v["name"] if len(v["name"]) <= 60 else v["name"][:width - 1] + "…"
        assert row[2:].startswith(shown + " "), row
        for word, key in (("causality", "causality"), ("variability", "variability"), ("type", "type")):
            assert row[starts[word]:].split(" ")[0] == v[key], (word, row)
        assert row[:vr_end].endswith(f" {v['valueReference']}"), row  # value references, right-aligned
    long_row = rows[4]
    assert long_row[starts["unit"]:].startswith("m ") and long_row.endswith("the long one")


def test_a_misaligned_table_fails_the_check():
    """The check above, on the old layout (a name column of 18 characters), must fail."""
    header = f"  {'variable':<18} {'causality':<17} {'variability':<11}"
    row = f"  {LONG:<18} {'output':<17} {'continuous':<11}"
    assert row[header.index("causality"):].split(" ")[0] != "output"


def test_booleans_print_as_fmi_spells_them(counted, tmp_path):
    header, rows = table(cli("info", counted).stdout)
    by_name = {row[2:].split(" ")[0]: row for row in rows}
    start_end = header.index("start") + len("start")
    assert by_name["enabled"][:start_end].endswith(" false") and by_name["armed"][:start_end].endswith(" true")
    assert by_name["mode"][:start_end].endswith(" -3")
    text = cli("info", counted).stdout
    assert not re.search(r"\b(False|True|None)\b", text), text  # no Python spelling (no generationTool: 'unknown')
    info = json.loads(cli("info", counted, "--json").stdout)
    assert {v["name"]: v["start"] for v in info["variables"]}["enabled"] is False  # JSON's own false


def test_a_system_files_boolean_start_values_and_long_component_names(tmp_path, stair_fmu):
    name = "c" * 40
    system = tmp_path / "s.yaml"
    system.write_text(f"components:\n  {name}: {{fmu: {stair_fmu.path}, start: {{max_step: 1.0}}}}\n"
                      f"  short: {{fmu: {stair_fmu.path}}}\n")
    text = cli("info", system).stdout
    rows = [line for line in text.splitlines() if line.startswith("    ") and "StairFmu.fmu" in line]
    assert len(rows) == 2 and len({row.index("StairFmu.fmu") for row in rows}) == 1, rows
