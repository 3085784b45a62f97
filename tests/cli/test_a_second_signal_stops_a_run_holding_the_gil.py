"""A second SIGTERM (or a second Ctrl-C) stops a run at once even while a plain pythonfmu FMU holds the GIL in one C
call (`sum(range(10**13))` in do_step), when the hard-stop watcher thread cannot run: the handlers are one-shot at
the C level (SA_RESETHAND), so the second signal kills the process by its default action. The contrast (must fail
without the change): PHD_COSIM_ONE_SHOT_HANDLERS=0 keeps Python's handler, and the process lives on. Processes are
stopped by PID."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.support.plain_fmus import build_plain_fmu

ROOT = Path(__file__).resolve().parents[2]

GIL_HOG = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class GilHog(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = current_time + step_size
        if current_time >= 0.25:
            open({marker!r}, "w").close()
            sum(range(10**13))  # one C call holding the GIL for hours
        return True
'''


@pytest.fixture(scope="module")
def gil_hog(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gil_hog")
    marker = folder / "hogging"
    return build_plain_fmu(folder / "src", "gil_hog", GIL_HOG.format(marker=str(marker))), marker


def _start(fmu, out, one_shot: bool) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PHD_COSIM_ONE_SHOT_HANDLERS": "1" if one_shot else "0"}
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", "simulate", fmu, "--stop-time", "1", "--step", "0.05",
                             "--out", out, "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)


def _wait_for(marker: Path, process, seconds=60.0) -> None:
    deadline = time.monotonic() + seconds
    while not marker.exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the FMU never reached its long call"
        time.sleep(0.1)
    time.sleep(0.3)  # inside sum()


def _gone_within(process, seconds: float) -> bool:
    try:
        process.wait(timeout=seconds)
        return True
    except subprocess.TimeoutExpired:
        return False


@pytest.mark.parametrize("signum, pause", [(signal.SIGTERM, 1.0), (signal.SIGINT, 0.5)], ids=["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("one_shot", [True, False], ids=["one-shot handlers", "Python's handler (contrast)"])
def test_a_second_signal_stops_a_run_whose_fmu_holds_the_gil(gil_hog, tmp_path, signum, pause, one_shot):
    fmu, marker = gil_hog
    marker.unlink(missing_ok=True)
    process = _start(fmu, tmp_path / "rows.csv", one_shot)
    try:
        _wait_for(marker, process)
        process.send_signal(signum)
        time.sleep(pause)
        assert process.poll() is None  # one signal only sets a flag the step loop reads after the step
        process.send_signal(signum)
        gone = _gone_within(process, 2.0)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
        process.communicate()
    if one_shot:
        assert gone and process.returncode == -signum  # the kernel's default action: killed by the signal
    else:
        assert not gone  # the defect: the watcher thread needs the GIL, so the second signal waits for it


def test_the_handlers_stay_one_shot_while_a_watcher_is_active():
    """SA_RESETHAND while stop_on_signals is active, also after signal_guard.rearm() (signal.signal drops it) and
    after a nested context ends; gone once the outermost ends."""
    from cosim.platform import interrupts, one_shot_handlers, signal_guard

    if not one_shot_handlers.SUPPORTED:
        pytest.skip("one-shot handlers need Linux with glibc")
    assert not one_shot_handlers.is_one_shot(signal.SIGTERM)
    with interrupts.stop_on_signals():
        assert all(one_shot_handlers.is_one_shot(s) for s in (signal.SIGINT, signal.SIGTERM))
        signal_guard.rearm()
        assert all(one_shot_handlers.is_one_shot(s) for s in (signal.SIGINT, signal.SIGTERM))
        with interrupts.stop_on_signals():
            pass
        assert all(one_shot_handlers.is_one_shot(s) for s in (signal.SIGINT, signal.SIGTERM))
    assert not any(one_shot_handlers.is_one_shot(s) for s in (signal.SIGINT, signal.SIGTERM))
