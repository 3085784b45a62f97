"""A second SIGTERM stops a command at once (exit 143, one line), as a second Ctrl-C does, even while an FMU is stuck
inside one doStep, where the first SIGTERM (a flag read between macro steps) cannot stop the run. The FMU is our C
EndFmu with end_mode = 5 (fmi2DoStep past fail_at sleeps forever); the processes are stopped by PID."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _start_stuck_run(end_fmu, tmp_path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PHD_COSIM_END_SECONDS": "1"}
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--set", "end_mode=5",
                             "--set", "fail_at=0.35", "--out", tmp_path / "rows.csv", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _wait_until_stuck(process, seconds=20.0) -> None:
    """The run is inside the hanging doStep once its CPU time stops growing (it sleeps there)."""
    import psutil

    deadline, last = time.monotonic() + seconds, None
    while time.monotonic() < deadline:
        time.sleep(0.5)
        cpu = sum(psutil.Process(process.pid).cpu_times()[:2])
        if last is not None and cpu == last:
            return
        last = cpu
    pytest.fail("the run never reached its hanging step")


@pytest.mark.parametrize("pause", [0.2, 2.5], ids=["soon after", "later than the Ctrl-C window"])
def test_a_second_sigterm_stops_a_run_stuck_in_an_fmu_at_once(end_fmu, tmp_path, pause):
    process = _start_stuck_run(end_fmu, tmp_path)
    try:
        _wait_until_stuck(process)
        process.send_signal(signal.SIGTERM)
        time.sleep(pause)
        assert process.poll() is None  # the must-fail half: one SIGTERM cannot stop a step that never returns
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.communicate()
    assert process.returncode == 143, err
    assert err.strip().splitlines()[-1] == "phd-cosim: interrupted twice (SIGTERM): stopped at once"


def test_one_sigterm_stops_a_healthy_run_at_a_step_boundary(end_fmu, tmp_path):
    """The contrast: the first SIGTERM alone ends a command whose FMU calls return (exit 143, its own line)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--stop-time", "1e6",
                                "--step", "0.1", "--out", tmp_path / "rows.csv", "--quiet"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        time.sleep(2)
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.communicate()
    assert process.returncode == 143, err
    assert "phd-cosim simulate: interrupted by SIGTERM" in err and "stopped at once" not in err
