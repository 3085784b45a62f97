"""A test run that is itself told to stop (SIGTERM from a CI's time limit or `timeout`, SIGHUP from a closed
terminal) stops every process its tests started before it ends (tests/support/time_limits.py): seen before, a pytest
ended by `timeout` left a test's valgrind run going for 24 minutes. Without the plugin they survive (the case that
must fail)."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

ROOT = Path(__file__).resolve().parents[2]

WAITING = '''
import subprocess, sys, time
from pathlib import Path

def test_waits_with_children():
    sleeper = [sys.executable, "-c", "import time; time.sleep(600)"]
    child = subprocess.Popen(sleeper)
    session = subprocess.Popen(sleeper, start_new_session=True)
    Path(__file__).with_name("pids").write_text(f"{child.pid} {session.pid}")
    time.sleep(600)
'''


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def run_and_stop(folder: Path, plugin: bool, signum: int) -> tuple[int, list[int]]:
    (folder / "test_waiting.py").write_text(WAITING)
    (folder / "pytest.ini").write_text("[pytest]\ntimeout = 300\ntimeout_method = signal\n")
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-c", str(folder / "pytest.ini"),
               "--rootdir", str(folder), str(folder / "test_waiting.py")]
    if plugin:
        command[3:3] = ["-p", "tests.support.time_limits"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.Popen(command, cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)
    pids: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while not (folder / "pids").exists() or not (folder / "pids").read_text().strip():
            assert time.monotonic() < deadline and run.poll() is None, "the child pytest did not start its test"
            time.sleep(0.05)
        pids = [int(p) for p in (folder / "pids").read_text().split()]
        run.send_signal(signum)
        code = run.wait(60)
        deadline = time.monotonic() + 5
        while any(alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        return code, [p for p in pids if alive(p)]
    finally:
        for pid in [run.pid, *pids]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        run.wait(10)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_stopped_run_stops_what_its_tests_started(tmp_path, signum):
    code, left = run_and_stop(tmp_path, plugin=True, signum=signum)
    assert code == -signum and left == [], (code, left)


def test_without_the_plugin_they_survive(tmp_path):
    code, left = run_and_stop(tmp_path, plugin=False, signum=signal.SIGTERM)
    assert code == -signal.SIGTERM and len(left) == 2, (code, left)
