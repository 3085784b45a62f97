"""A signal or --timeout stops a run inside a macro step that the master splits at clock ticks (cosim.master.
event_points): the stop flag is seen between the pieces as between macro steps, so the run ends at that piece's
boundary (the message's time is the piece's) with the rows so far, not at the end of a step of 10^5 ticks.

The clocked controller ticks every 1e-8 s, so its single 1 ms macro step is 10^5 pieces (seconds of work); the
signal comes at a random time inside it. The processes are stopped by PID."""
from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.support.fmi3_fixtures import controller_clocked_fmu, plant_fmi3_fmu  # noqa: F401 - fixtures

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.gcc, pytest.mark.timeout(120)]
STEP = 0.001  # [s] the one macro step


def _system_file(tmp_path, ctrl, plant) -> Path:
    path = tmp_path / "cl.yaml"
    path.write_text(f"""components:
  ctrl: {{fmu: {ctrl.path}, start: {{law: 2, k: 30.0, b: 1.83, sample_period: 1.0e-8}}}}
  plant: {{fmu: {plant.path}, start: {{J: 0.187}}}}
connections:
  - {{from: plant.q_meas, to: ctrl.q}}
  - {{from: plant.qd_meas, to: ctrl.qd}}
  - {{from: ctrl.tau, to: plant.tau_cmd}}
signals:
  ctrl.q_des: {{kind: step, time: 0.0, after: 1.0}}
record: [plant.q, ctrl.tau]
experiment: {{stop_time: {STEP}, step: {STEP}}}
""")
    return path


def _start(system: Path, out: Path, *options) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", "simulate", str(system), "--out", str(out),
                             "--quiet", *options], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)


def _wait_until_stepping(process, cpu_seconds=2.0, limit=60.0) -> None:
    """The run is inside its split step once it has used more CPU than its start-up takes (about 1 s)."""
    import psutil

    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        if process.poll() is not None:
            pytest.fail(f"the run ended before the signal: {process.communicate()}")
        if sum(psutil.Process(process.pid).cpu_times()[:2]) > cpu_seconds:
            return
        time.sleep(0.05)
    pytest.fail("the run never reached its split step")


def _stopped_at(stderr: str) -> float:
    times = re.findall(r"(?:at|stopped at) t = ([0-9.e+-]+) s", stderr)
    assert times, stderr
    return float(times[-1])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_a_run_between_the_pieces_of_a_split_step(controller_clocked_fmu, plant_fmi3_fmu, tmp_path,
                                                                 signum):
    system = _system_file(tmp_path, controller_clocked_fmu, plant_fmi3_fmu)
    process = _start(system, tmp_path / "rows.csv")
    try:
        _wait_until_stepping(process, cpu_seconds=1.5 + random.uniform(0.0, 2.0))
        os.kill(process.pid, signum)
        sent = time.monotonic()
        _, stderr = process.communicate(timeout=30)
        took = time.monotonic() - sent
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 128 + int(signum), stderr
    assert took < 3.0, f"stopped {took:.1f} s after the signal: {stderr}"
    t = _stopped_at(stderr)
    assert 0.0 < t < STEP, stderr  # a piece's boundary inside the one macro step
    assert f"interrupted by {signal.Signals(signum).name} at t = " in stderr
    rows = (tmp_path / "rows.csv").read_text().splitlines()
    assert len(rows) == 2  # the header and the row at t = 0: the rows so far


def test_the_timeout_stops_a_run_between_the_pieces_of_a_split_step(controller_clocked_fmu, plant_fmi3_fmu,
                                                                    tmp_path):
    system = _system_file(tmp_path, controller_clocked_fmu, plant_fmi3_fmu)
    timeout = round(random.uniform(2.0, 4.0), 2)
    started = time.monotonic()
    process = _start(system, tmp_path / "rows.csv", "--timeout", str(timeout))
    try:
        _, stderr = process.communicate(timeout=60)
        took = time.monotonic() - started
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 1, stderr
    assert f"the run exceeded its wall-clock limit of {timeout!r} s" in stderr or \
        f"wall-clock limit of {timeout} s" in stderr, stderr
    assert 0.0 < _stopped_at(stderr) < STEP, stderr
    assert took < timeout + 5.0, f"{took:.1f} s for a {timeout} s limit: {stderr}"
