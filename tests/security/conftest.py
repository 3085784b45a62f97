"""Shared pieces of the attacks on file handling: a sentinel folder outside the place a hostile file may touch
(snapshotted before and after), a valid SSP to make hostile variants of, and the CLI run in-process or as a
subprocess of this worktree's code."""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import write_ssp

ROOT = Path(__file__).resolve().parents[2]


def snapshot(folder: Path) -> dict:
    """Every entry under `folder`: kind, mode, size, content hash or link target."""
    state = {}
    for path in sorted(folder.rglob("*")) + [folder]:
        st = path.lstat()
        if path.is_symlink():
            state[str(path)] = ("link", os.readlink(path))
        elif path.is_file():
            state[str(path)] = ("file", st.st_mode, hashlib.sha256(path.read_bytes()).hexdigest())
        else:
            state[str(path)] = ("other", st.st_mode, sorted(p.name for p in path.iterdir()) if path.is_dir() else 0)
    return state


class Sentinel:
    """A folder with a secret and a victim file that no hostile file may read, change or add to."""

    SECRET = "root:x:0:0:sentinel-secret-7f3a:/root:/bin/bash"

    def __init__(self, base: Path):
        self.path = base / "sentinel"
        (self.path / "deep").mkdir(parents=True)
        (self.path / "secret.txt").write_text(self.SECRET + "\n")
        (self.path / "victim.fmu").write_bytes(b"original bytes")
        (self.path / "table.csv").write_text("time,u\n0.0,3.0\n1.0,3.0\n")
        self.before = snapshot(self.path)

    def unchanged(self) -> bool:
        return snapshot(self.path) == self.before


@pytest.fixture
def sentinel(tmp_path) -> Sentinel:
    return Sentinel(tmp_path)


@pytest.fixture
def work(tmp_path, monkeypatch) -> Path:
    """The folder the attacked command runs in (its cwd): the hostile file's own place."""
    folder = tmp_path / "work" / "inner"
    folder.mkdir(parents=True)
    monkeypatch.chdir(folder)
    return folder


@pytest.fixture(scope="session")
def loop_members(controller_fmu, plant_fmu, tmp_path_factory) -> dict:
    """The members of a valid standard-loop SSP (50 ms run), to build hostile variants from."""
    path = tmp_path_factory.mktemp("security_ssp") / "loop.ssp"
    write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1.0}, {}), path, stop_time=0.05)
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def write_zip(path: Path, members: dict, compression=zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(path, "w", compression) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def run_cli(capsys, *args) -> tuple[int, str]:
    """(exit code, stderr) of `phd-cosim ARGS` run in this process."""
    from cosim.cli import main

    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def cli_process(*args, cwd=None, env=None, umask=None, **kwargs) -> subprocess.Popen:
    """`python -m cosim.cli ARGS` of this worktree as a child process (stdout/stderr piped)."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd, env=environment,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=(lambda: os.umask(umask)) if umask is not None else None, **kwargs)


def assert_refused(code: int, err: str, *names: str) -> None:
    """Exit code 2 and one line that names each of `names` (the file, the offending name or path)."""
    assert code == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    for name in names:
        assert name in err, (name, err)
