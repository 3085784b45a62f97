"""A write that fails (a full disk: /dev/full answers every write with ENOSPC) is one line naming the output and
the reason, exit 1; never a bare 'OSError: [Errno 28]'."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FULL = "/dev/full"
pytestmark = pytest.mark.skipif(not os.path.exists(FULL), reason="needs /dev/full (Linux)")


def cli(*args, stdout=subprocess.PIPE) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], env=env, stdout=stdout,
                          stderr=subprocess.PIPE, text=True, timeout=120)


def _one_line_naming(done: subprocess.CompletedProcess, output: str) -> None:
    assert done.returncode == 1, done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
    assert done.stderr.endswith(f": {output}: not written: {os.strerror(28)}\n"), done.stderr
    assert "Errno" not in done.stderr and "OSError" not in done.stderr


def test_a_full_results_file_is_named(gain_fmu):
    _one_line_naming(cli("simulate", gain_fmu.path, "--out", FULL, "--quiet"), FULL)


@pytest.mark.parametrize("command", [["simulate", "{fmu}", "--out", "-", "--quiet"], ["info", "{fmu}", "--json"],
                                     ["info", "{fmu}"]])
def test_a_full_standard_output_is_named(gain_fmu, command):
    args = [a.format(fmu=gain_fmu.path) for a in command]
    with open(FULL, "w") as full:
        _one_line_naming(cli(*args, stdout=full), "standard output")
    done = cli(*args)  # contrast: the same command with room to write
    assert done.returncode == 0 and done.stdout and not done.stderr, done.stderr
