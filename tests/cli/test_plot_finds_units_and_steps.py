"""`phd-cosim plot`: a CSV with no FMU to take units from gets one note naming --units-from and is still plotted;
the discrete variables of the FMUs (StairFmu's XML: no_set_prior is a discrete Real, counter an Integer) reach the
plot from an .npz's metadata and from a CSV's FMU."""
from __future__ import annotations

import shutil

import pytest

from cosim.cli.commands.plot import csv_units
from cosim.formats.results import read_csv, read_npz
from tests.support.cli_run import cli


@pytest.fixture(scope="module")
def stair_csv(tmp_path_factory, stair_fmu):
    folder = tmp_path_factory.mktemp("stairs")
    shutil.copy(stair_fmu.path, folder / "StairFmu.fmu")
    run = cli("simulate", folder / "StairFmu.fmu", "--stop-time", "1", "--record", "y", "no_set_prior", "counter",
              "--out", folder / "r.csv", "--quiet")
    assert run.returncode == 0, run.stderr
    alone = folder / "alone"
    alone.mkdir()
    shutil.copy(folder / "r.csv", alone / "r.csv")
    return folder


def test_a_csv_without_its_fmu_gets_one_note_naming_units_from_and_is_plotted(stair_csv):
    alone = stair_csv / "alone"
    run = cli("plot", alone / "r.csv", "--out", alone / "r.png", cwd=alone)
    assert run.returncode == 0 and (alone / "r.png").stat().st_size > 1000, run.stderr
    assert run.stderr.count("\n") == 1 and "--units-from" in run.stderr and "StairFmu.fmu" in run.stderr, run.stderr
    run = cli("plot", alone / "r.csv", "--out", alone / "r.png", "--units-from", stair_csv / "StairFmu.fmu",
              cwd=alone)
    assert run.returncode == 0 and run.stderr == "", run.stderr
    run = cli("plot", stair_csv / "r.csv", "--out", stair_csv / "r.png", cwd=stair_csv)  # the FMU beside it
    assert run.returncode == 0 and run.stderr == "", run.stderr


def test_the_fmus_discrete_variables_reach_the_plot(stair_csv):
    units, discrete, missing = csv_units(read_csv(stair_csv / "r.csv"), stair_csv / "r.csv", [])
    assert discrete == ["StairFmu.no_set_prior", "StairFmu.counter"] and missing == []
    assert units["StairFmu.y"] == "" and units["time"] == "s"
    _, none, missing = csv_units(read_csv(stair_csv / "r.csv"), stair_csv / "alone" / "r.csv", [])
    assert (none, missing) == ([], ["StairFmu"])  # neither beside the copy nor in the current folder


def test_an_npz_keeps_the_discrete_names_for_plot(stair_csv):
    out = stair_csv / "r.npz"
    run = cli("simulate", stair_csv / "StairFmu.fmu", "--stop-time", "1", "--record", "y", "no_set_prior", "counter",
              "--out", out, "--quiet", "--plot")
    assert run.returncode == 0 and (stair_csv / "r.png").is_file(), run.stderr
    assert read_npz(out)[1]["discrete"] == ["StairFmu.no_set_prior", "StairFmu.counter"]
