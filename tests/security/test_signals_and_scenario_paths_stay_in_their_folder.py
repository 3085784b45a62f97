"""A signals file (typed or loaded from beside a downloaded SSP) only reads CSV tables in its own folder or below,
unless the user types --allow-outside-paths, and never echoes a file it was not meant to read; a scenario's name
cannot place report or figure files outside --out."""
import os

import pytest

from conftest import Sentinel, assert_refused, run_cli, write_zip

TABLE = "signals:\n  plant.tau_dist: {{kind: table, csv: '{csv}'}}\n"


@pytest.fixture
def downloaded(loop_members, tmp_path):
    """A folder as a download leaves it: loop.ssp and, beside it, the signals file loaded automatically."""
    folder = tmp_path / "downloads"
    folder.mkdir()
    return write_zip(folder / "loop.ssp", loop_members)


def simulate(capsys, ssp, *extra):
    return run_cli(capsys, "simulate", ssp, "--step", "0.01", "--quiet", "--out", ssp.with_suffix(".csv"), *extra)


@pytest.mark.parametrize("csv", ["SECRET", "../sentinel/secret.txt", "sub/../../sentinel/secret.txt"])
def test_a_table_path_outside_the_signals_files_folder_is_refused_without_reading_it(downloaded, sentinel, capsys,
                                                                                     csv):
    csv = csv.replace("SECRET", str(sentinel.path / "secret.txt"))
    signals = downloaded.with_name("loop.signals.yaml")
    signals.write_text(TABLE.format(csv=csv))
    code, err = simulate(capsys, downloaded)
    assert_refused(code, err, str(signals), repr(csv), "outside the folder", "--allow-outside-paths")
    assert Sentinel.SECRET.split(":")[0] + ":x" not in err and "sentinel-secret" not in err
    assert sentinel.unchanged() and not downloaded.with_suffix(".csv").exists()


def test_a_symlink_in_the_folder_that_leads_out_is_refused(downloaded, sentinel, capsys):
    (downloaded.parent / "table.csv").symlink_to(sentinel.path / "secret.txt")
    signals = downloaded.with_name("loop.signals.yaml")
    signals.write_text(TABLE.format(csv="table.csv"))
    assert_refused(*simulate(capsys, downloaded), str(signals), "'table.csv'", "outside the folder")


def test_an_auto_loaded_signals_file_that_is_a_symlink_out_is_not_read(downloaded, sentinel, capsys):
    signals = downloaded.with_name("loop.signals.yaml")
    signals.symlink_to(sentinel.path / "secret.txt")
    code, err = simulate(capsys, downloaded)
    assert_refused(code, err, str(signals), "outside its folder")
    assert "sentinel-secret" not in err


def test_tables_in_the_folder_or_below_are_read_and_the_flag_allows_outside(downloaded, sentinel, capsys):
    """The same signals file works with a table below its folder, and with one outside once the user allows it."""
    sub = downloaded.parent / "data"
    sub.mkdir()
    (sub / "u.csv").write_text("time,u\n0.0,2.0\n")
    signals = downloaded.with_name("loop.signals.yaml")
    signals.write_text(TABLE.format(csv="data/u.csv"))
    code, err = simulate(capsys, downloaded)
    assert code == 0, err
    signals.write_text(TABLE.format(csv=sentinel.path / "table.csv"))
    assert simulate(capsys, downloaded)[0] == 2
    code, err = simulate(capsys, downloaded, "--allow-outside-paths")
    assert code == 0, err
    assert sentinel.unchanged()


def test_a_table_that_is_not_a_regular_file_is_refused(downloaded, capsys):
    os.mkfifo(downloaded.parent / "pipe.csv")  # reading it would block forever
    signals = downloaded.with_name("loop.signals.yaml")
    signals.write_text(TABLE.format(csv="pipe.csv"))
    assert_refused(*simulate(capsys, downloaded), str(signals), "'pipe.csv'", "is a pipe, not a file")


HOSTILE_SCENARIO = """name: "{name}"
kind: hysteresis
amplitude: 1.0
omega: 6.283185307179586
samples_per_period: 50
settings:
  - {{name: "{name}", k: 10.0, beta: 0.5, delta: 0.05, nu: 0.05}}
"""


@pytest.mark.parametrize("name", ["../../sentinel/deep/x", "/SENTINEL/deep/y"])
def test_a_scenario_name_cannot_place_files_outside_out(tmp_path, sentinel, capsys, name):
    name = name.replace("/SENTINEL", str(sentinel.path))
    scenario = tmp_path / "hostile.yaml"
    scenario.write_text(HOSTILE_SCENARIO.format(name=name))
    out = tmp_path / "a" / "b" / "out"
    code, err = run_cli(capsys, "run", scenario, "--out", out)
    assert code == 0, err
    written = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {"report.md", "results.json"} <= written and any(n.endswith(".png") for n in written)
    assert all("/" not in n or n.startswith("fmu/") for n in written), written
    assert sentinel.unchanged() and sorted(p.name for p in tmp_path.iterdir()) == ["a", "hostile.yaml", "sentinel"]
