"""The time limits of the suite (tests/support/time_limits.py): a child pytest runs a generated test file whose tests
hang and start processes (a plain child, one in a session of its own, an orphan whose parent exited); it must end
within the limit with the hanging tests failed, the others passed, and none of those processes left."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[2]
LIMIT, SLOW_LIMIT = 3, 8  # [s], given to the child pytest

HANGING = '''
import subprocess, sys, time
from pathlib import Path

import pytest

SLEEPER = [sys.executable, "-c", "import time; time.sleep(600)"]
ORPHAN = [sys.executable, "-c", "import subprocess, sys; p = subprocess.Popen([sys.executable, '-c', "
          "'import time; time.sleep(600)'], start_new_session=True, stdout=subprocess.DEVNULL, "
          "stderr=subprocess.DEVNULL); print(p.pid)"]  # its sleeper outlives it


def record(name, pid):
    Path(__file__).with_name(name).write_text(str(pid))


def test_hangs_with_children():
    record("child.pid", subprocess.Popen(SLEEPER).pid)
    record("session.pid", subprocess.Popen(SLEEPER, start_new_session=True).pid)
    record("orphan.pid", int(subprocess.run(ORPHAN, capture_output=True, text=True, timeout=60).stdout))
    assert all(path.is_file() for path in Path(__file__).parent.glob("*.pid"))
    time.sleep(600)


def test_a_plain_test_over_the_plain_limit_fails():
    time.sleep({over})


@pytest.mark.slow
def test_a_slow_test_under_the_slow_limit_passes():
    time.sleep({over})


def test_a_quick_test_passes():
    pass
'''


def child_pytest(folder: Path, plugin: bool) -> tuple[subprocess.CompletedProcess, float]:
    (folder / "test_hanging.py").write_text(HANGING.replace("{over}", str(LIMIT + 1)))
    (folder / "pytest.ini").write_text(f"[pytest]\ntimeout = {LIMIT}\nslow_timeout = {SLOW_LIMIT}\n"
                                       "timeout_method = signal\nmarkers = slow: slow\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-c", str(folder / "pytest.ini"),
               "--rootdir", str(folder), str(folder / "test_hanging.py")]
    if plugin:
        command[3:3] = ["-p", "tests.support.time_limits"]
    started = time.monotonic()
    run = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, timeout=300)
    return run, time.monotonic() - started


def pids(folder: Path) -> dict[str, int]:
    return {name: int((folder / f"{name}.pid").read_text()) for name in ("child", "session", "orphan")}


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def test_a_hanging_test_fails_within_its_limit_and_its_processes_are_stopped(tmp_path):
    run, seconds = child_pytest(tmp_path, plugin=True)
    text = run.stdout + run.stderr
    assert run.returncode == 1, text
    assert "2 failed, 2 passed" in text, text
    assert "FAILED test_hanging.py::test_hangs_with_children" in text, text
    assert "FAILED test_hanging.py::test_a_plain_test_over_the_plain_limit_fails" in text, text
    assert "Timeout" in text, text
    # the hanging test's 3 s, the plain one's 3 s, the slow one's 4 s, the child pytest's start and the stops
    assert seconds < 120, seconds
    started = pids(tmp_path)
    assert all(pid > 0 for pid in started.values()), started
    assert [name for name, pid in started.items() if alive(pid)] == [], text


def test_without_the_plugin_the_same_processes_survive_the_time_limit(tmp_path):
    """The case that must fail: pytest-timeout alone fails the test but leaves its processes running (so the test
    above sees the plugin's work, not processes that ended by themselves)."""
    run, _ = child_pytest(tmp_path, plugin=False)
    started = pids(tmp_path)
    try:
        assert run.returncode == 1 and "FAILED test_hanging.py::test_hangs_with_children" in run.stdout, run.stdout
        assert alive(started["session"]) and alive(started["orphan"]), (started, run.stdout)
    finally:
        for pid in started.values():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
