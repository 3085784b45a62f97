"""`phd-cosim simulate X.fmu` writes the CSV `fmpy simulate X.fmu` writes: every output of every type, in fmpy's
column order, the same text cell for cell (Integers `9`, Booleans `True`), read back in fmpy's dtypes; a Stair that
ends the run ends with fmpy's last row and the note names that row's time; `--record "*"` gives each variable once
and no `time` of a component; `plot` draws typed columns and refuses a file with only `time` in one line."""
from __future__ import annotations

import csv
import subprocess
import sys

import pytest
from fmpy import simulate_fmu

from cosim.formats.results import read_csv
from tests.support.typed_fmu import COLUMNS, build_typed_fmu

TIMEOUT = 180


@pytest.fixture(scope="module")
def typed_fmu(tmp_path_factory):
    return build_typed_fmu(tmp_path_factory.mktemp("typed"), "typed_outputs_cli")


def ours(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=TIMEOUT, cwd=cwd)


def fmpy_csv(fmu, out, *args):
    run = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(fmu), "--output-file", str(out),
                          *map(str, args)], capture_output=True, text=True, timeout=TIMEOUT)
    assert run.returncode == 0, run.stderr
    return rows_of(out)


def rows_of(path) -> list[list[str]]:
    with open(path, newline="") as f:
        return list(csv.reader(f))


def test_the_csv_of_a_typed_fmu_equals_fmpys_cell_for_cell(typed_fmu, tmp_path):
    run = ours("simulate", typed_fmu, "--stop-time", 2, "--step", 0.25, "--set", "u=0.25", "--set", "n=5",
               "--set", "b=true", "--out", tmp_path / "ours.csv", "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    theirs = fmpy_csv(typed_fmu, tmp_path / "fmpy.csv", "--stop-time", 2, "--output-interval", 0.25,
                      "--start-values", "u", 0.25, "n", 5, "b", "true")
    mine = rows_of(tmp_path / "ours.csv")
    assert theirs[0] == ["time", *COLUMNS]
    assert mine[0] == ["time", *(f"TypedOutputs.{c}" for c in COLUMNS)]
    assert len(mine) == len(theirs) == 10 and mine[1:] == theirs[1:]  # every cell's text
    assert mine[1][COLUMNS.index("count") + 1] == "-2" and mine[2][-1] == "False"  # 3*0 - 7 + 5; (k odd) != b
    reference = simulate_fmu(str(typed_fmu), stop_time=2.0, output_interval=0.25,
                             start_values={"u": 0.25, "n": 5, "b": True})
    back = read_csv(tmp_path / "ours.csv")
    assert [back.dtype[k] for k in range(7)] == [reference.dtype[k] for k in range(7)]
    assert back.tobytes() == reference.tobytes()


def test_a_stair_that_ends_the_run_ends_with_fmpys_last_row_and_the_note_names_its_time(stair_fmu, tmp_path):
    run = ours("simulate", stair_fmu.path, "--set", "stop_time=8.9", "--stop-time", 10, "--step", 0.25, "--out",
               tmp_path / "ours.csv", "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    theirs = fmpy_csv(stair_fmu.path, tmp_path / "fmpy.csv", "--start-values", "stop_time", 8.9, "--stop-time", 10,
                      "--output-interval", 0.25)
    mine = rows_of(tmp_path / "ours.csv")
    assert [n.removeprefix("StairFmu.") for n in mine[0]] == theirs[0]
    assert mine[1:] == theirs[1:] and mine[-1][0] == "8.9" and mine[-2][0] == "8.75"
    assert mine[-1][theirs[0].index("counter")] == "36"  # an Integer, counted in the last step
    assert "asked to terminate the simulation at t = 8.9 s" in run.stderr
    assert "37 rows written to" in run.stderr and "the last at t = 8.9 s" in run.stderr, run.stderr


def test_record_star_gives_each_variable_once_and_no_time_of_a_component(typed_fmu, tmp_path):
    run = ours("simulate", typed_fmu, "--stop-time", 1, "--step", 0.5, "--record", "*", "y", "TypedOutputs.*",
               "--out", tmp_path / "r.csv", "--quiet", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    header = rows_of(tmp_path / "r.csv")[0]
    assert len(header) == len(set(header)) == 1 + 9  # the 6 outputs, 3 inputs; not the parameter `time`
    assert header.count("time") == 1 and "TypedOutputs.time" not in header
    explicit = ours("simulate", typed_fmu, "--stop-time", 1, "--step", 0.5, "--record", "time", "--out",
                    tmp_path / "t.csv", "--quiet", cwd=tmp_path)  # named in full it is recorded
    assert explicit.returncode == 0 and rows_of(tmp_path / "t.csv")[0] == ["time", "TypedOutputs.time"]


def test_plot_draws_typed_columns_and_refuses_a_file_with_only_time(typed_fmu, tmp_path):
    assert ours("simulate", typed_fmu, "--stop-time", 1, "--step", 0.25, "--out", tmp_path / "r.csv", "--quiet",
                cwd=tmp_path).returncode == 0
    drawn = ours("plot", tmp_path / "r.csv", "--out", tmp_path / "r.png", cwd=tmp_path)
    assert drawn.returncode == 0, drawn.stderr
    assert (tmp_path / "r.png").stat().st_size > 1000
    only_time = tmp_path / "only_time.csv"
    only_time.write_text("time\n0.0\n0.5\n")
    refused = ours("plot", only_time, cwd=tmp_path)
    assert refused.returncode == 2 and not (tmp_path / "only_time.png").exists()
    assert refused.stderr.strip().splitlines() == [
        f"phd-cosim plot: {only_time}: the result has no columns besides time; nothing to plot"]
