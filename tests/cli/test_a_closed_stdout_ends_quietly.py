"""A reader of standard output that went away (`phd-cosim info X.fmu | head -5`) ends any command quietly: exit
141 (128 + SIGPIPE, as a command killed by SIGPIPE; the output is incomplete), nothing on stderr, no traceback;
`simulate --out -` writes its result nowhere else. The pipe's read end is closed before the command starts, so
every write fails (a `head` that exits later makes the same error, by chance of timing)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(args, cwd: Path, closed: bool) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "TMPDIR": str(cwd)}
    read, write = os.pipe()
    if closed:
        os.close(read)
    try:
        return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], stdout=write,
                              stderr=subprocess.PIPE, cwd=cwd, env=env, text=True, timeout=300)
    finally:
        os.close(write)
        if not closed:
            os.close(read)


COMMANDS = {
    "info": lambda fmus: ["info", fmus / "PHDController.fmu"],
    "simulate --out -": lambda fmus: ["simulate", fmus / "ArmPlant.fmu", "--stop-time", "2", "--out", "-"],
    "match": lambda fmus: ["match", "--k-pd", "30", "--b-pd", "1.83", "--inertia", "0.187"],
    "match --json": lambda fmus: ["match", "--k-pd", "30", "--b-pd", "1.83", "--inertia", "0.187", "--json"],
    "build": lambda fmus: ["build", "--out", fmus],
    "host-env": lambda fmus: ["host-env"],
    "--version": lambda fmus: ["--version"],
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fmus")
    from cosim.fmus.build import build_controller
    from cosim.fmus.plant_build import build_plant

    build_controller(folder), build_plant(folder)
    return folder


@pytest.mark.parametrize("name", list(COMMANDS))
def test_a_closed_stdout_is_exit_141_and_silence(fmus, tmp_path, name):
    args = COMMANDS[name](fmus)
    done = run(args, tmp_path, closed=False)  # the same command with a reader: it works and writes something
    if name != "--version":  # argparse's action=version exits 0 whatever
        assert done.returncode == 0, done.stderr
    closed = run(args, tmp_path, closed=True)
    if name == "--version":
        assert closed.returncode in (0, 141) and closed.stderr == "", closed.stderr
        return
    assert (closed.returncode, closed.stderr) == (141, ""), closed.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [], list(tmp_path.iterdir())  # nothing written elsewhere


def test_help_into_a_closed_pipe_prints_no_traceback(tmp_path):
    for args in (["--help"], ["sweep", "--help"], ["simulate", "--help"]):
        closed = run(args, tmp_path, closed=True)
        assert closed.returncode in (0, 141) and closed.stderr == "", (args, closed.stderr)
