"""An output named `time` is recorded by default as COMPONENT.time (columns carry the component's name, so it
cannot clash with the simulation time); fmpy, whose columns have no prefix, keeps only the simulation time."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support.plain_fmus import build_plain_fmu

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class TimeOut(Fmi2Slave):
    """Output `time` = 2 * the simulation time [s]; output y = 1."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time, self.y = 0.0, 1.0
        self.register_variable(Real("time", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.time = 2.0 * (current_time + step_size)
        return True
'''


@pytest.fixture(scope="module")
def time_fmu(tmp_path_factory) -> Path:
    return build_plain_fmu(tmp_path_factory.mktemp("time_out"), "time_out_fmu", SCRIPT)


def test_an_output_named_time_is_a_column_of_its_own(time_fmu: Path, tmp_path: Path):
    from fmpy import simulate_fmu

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "cosim.cli", "simulate", str(time_fmu), "--stop-time", "1",
                           "--step", "0.25", "--out", str(tmp_path / "r.csv"), "--quiet"], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = (tmp_path / "r.csv").read_text().splitlines()
    assert lines[0] == "time,TimeOut.time,TimeOut.y"
    rows = np.array([[float(c) for c in line.split(",")] for line in lines[1:]])
    t = np.arange(5) * 0.25
    assert np.array_equal(rows[:, 0], t) and np.array_equal(rows[1:, 1], 2.0 * t[1:]) and set(rows[:, 2]) == {1.0}
    theirs = simulate_fmu(str(time_fmu), stop_time=1.0, step_size=0.25, output_interval=0.25)
    assert theirs.dtype.names == ("time", "y")  # fmpy: one `time` column, the simulation time
    assert np.array_equal(theirs["time"], rows[:, 0])
