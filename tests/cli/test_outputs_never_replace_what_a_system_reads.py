"""An output is none of the files the run reads: not only the file named on the command line but the FMUs a
system file names and the CSV tables of its signals (through any link: the same file by device and inode)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


def cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def folder(tmp_path: Path, gain_fmu) -> Path:
    shutil.copy(gain_fmu.path, tmp_path / "G.fmu")
    (tmp_path / "tt.csv").write_text("time,u\n0,1\n1,2\n")
    experiment = {"stop_time": 0.3, "step": 0.1}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"components": {"g": {"fmu": "G.fmu"}},
                                                     "experiment": experiment}))
    (tmp_path / "s2.yaml").write_text(yaml.safe_dump({"components": {"g": {"fmu": "G.fmu"}}, "experiment": experiment,
                                                      "signals": {"g.u": {"kind": "table", "csv": "tt.csv"}}}))
    return tmp_path


def _intact(folder: Path, fmu: bytes, table: str) -> None:
    assert (folder / "G.fmu").read_bytes() == fmu
    assert (folder / "tt.csv").read_text() == table


def test_simulate_refuses_to_replace_a_table_or_an_fmu_the_system_file_names(folder: Path):
    fmu, table = (folder / "G.fmu").read_bytes(), (folder / "tt.csv").read_text()
    os.symlink("G.fmu", folder / "out.csv")
    for system, out, named in (("s2.yaml", "tt.csv", "tt.csv"), ("s.yaml", "out.csv", "G.fmu")):
        done = cli("simulate", system, "--out", out, "--quiet", cwd=folder)
        assert done.returncode == 2, done.stderr
        line = done.stderr.strip()
        assert "\n" not in line and f"--out {folder / out}" in line and f"is the input {folder / named}" in line
        _intact(folder, fmu, table)
    done = cli("simulate", "s2.yaml", "--out", "new.csv", "--quiet", cwd=folder)  # contrast: a new file is written
    assert done.returncode == 0, done.stderr
    rows = (folder / "new.csv").read_text().splitlines()
    assert rows[0].split(",")[:2] == ["time", "g.y"] and float(rows[1].split(",")[1]) == 2.0  # y = 2 u, u(0) = 1


def test_ssp_refuses_to_replace_a_table_or_an_fmu_the_system_file_names(folder: Path):
    fmu, table = (folder / "G.fmu").read_bytes(), (folder / "tt.csv").read_text()
    os.symlink("G.fmu", folder / "g.ssp")
    os.symlink("tt.csv", folder / "t.ssp")
    for system, out, named in (("s.yaml", "g.ssp", "G.fmu"), ("s2.yaml", "t.ssp", "tt.csv")):
        done = cli("ssp", system, "--signals-beside", "--out", out, cwd=folder)
        assert done.returncode == 2, done.stderr
        assert f"is the input {folder / named}" in done.stderr and done.stderr.count("\n") == 1
        _intact(folder, fmu, table)
    done = cli("ssp", "s.yaml", "--out", "fresh.ssp", cwd=folder)  # contrast
    assert done.returncode == 0, done.stderr
    assert (folder / "fresh.ssp").is_file()


def test_simulate_plot_refuses_a_figure_that_is_an_fmu_the_system_file_names(folder: Path):
    fmu, table = (folder / "G.fmu").read_bytes(), (folder / "tt.csv").read_text()
    os.symlink("G.fmu", folder / "r.png")
    done = cli("simulate", "s.yaml", "--out", "r.csv", "--plot", "--quiet", cwd=folder)
    assert done.returncode == 2 and f"--plot {folder / 'r.png'}: is the input {folder / 'G.fmu'}" in done.stderr
    _intact(folder, fmu, table)
    assert not (folder / "r.csv").exists()  # refused before the run
