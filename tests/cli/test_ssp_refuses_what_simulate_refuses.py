"""`ssp` writes no SSP that `simulate` would refuse to run: the checks the run makes when it couples the FMUs
(connections: units, types, an input connected twice; signals on connected inputs; recorded names) come first,
in one line naming the system file, exit 2, nothing written."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = {"stop_time": 0.3, "step": 0.1}


def cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


BAD = {
    "twice": ({"connections": [{"from": "a.y", "to": "c.u"}, {"from": "b.y", "to": "c.u"}]},
              "input c.u is connected twice"),
    "signal_and_connection": ({"connections": [{"from": "a.y", "to": "c.u"}],
                               "signals": {"c.u": {"kind": "constant", "value": 1.0}}},
                              "takes a connection or a signal, not both"),
    "output_as_input": ({"connections": [{"from": "a.y", "to": "c.y"}]}, "c.y"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_ssp_refuses_a_system_simulate_refuses(tmp_path: Path, gain_fmu, case):
    shutil.copy(gain_fmu.path, tmp_path / "G.fmu")
    extra, message = BAD[case]
    system = {"components": {n: {"fmu": "G.fmu"} for n in "abc"}, "experiment": EXPERIMENT, **extra}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(system))
    ran = cli("simulate", "s.yaml", "--out", "r.csv", "--quiet", cwd=tmp_path)
    assert ran.returncode == 2 and message in ran.stderr, ran.stderr
    written = cli("ssp", "s.yaml", "--out", "s.ssp", cwd=tmp_path)
    assert written.returncode == 2, written.stderr
    assert written.stderr.count("\n") == 1 and message in written.stderr and str(tmp_path / "s.yaml") in written.stderr
    assert not (tmp_path / "s.ssp").exists() and not (tmp_path / "s.signals.yaml").exists()


def test_a_chain_that_simulate_runs_is_written(tmp_path: Path, gain_fmu):
    shutil.copy(gain_fmu.path, tmp_path / "G.fmu")
    system = {"components": {n: {"fmu": "G.fmu"} for n in "abc"}, "experiment": EXPERIMENT,
              "connections": [{"from": "a.y", "to": "b.u"}, {"from": "b.y", "to": "c.u"}]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(system))
    written = cli("ssp", "s.yaml", "--out", "s.ssp", cwd=tmp_path)
    assert written.returncode == 0, written.stderr
    assert (tmp_path / "s.ssp").is_file()
