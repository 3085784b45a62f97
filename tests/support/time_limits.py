"""No test can hang the run: every test has a time limit (pytest-timeout, ini `timeout`; tests marked `slow` get
the larger ini `slow_timeout`), and every process a test starts that is still alive when the test ends (passed,
failed or timed out) is stopped by PID: SIGTERM, then SIGKILL. The test process is made a child subreaper
(Linux), so a grandchild whose parent died, or that started its own session, is still found among our
descendants; and a SIGTERM or SIGHUP to the test run stops them all before it ends the run.

Loaded by the repository's conftest.py; a pytest of its own loads it with `-p tests.support.time_limits` (the
repository on the path). A test that is stuck where the limit's SIGALRM cannot reach it (inside C code) ends the
run after BACKSTOP_SECONDS more, with its stacks and processes dumped and stopped, instead of hanging it."""
from __future__ import annotations

import ctypes
import faulthandler
import os
import signal
import sys
import threading

import psutil
import pytest

SLOW_MARKER = "slow"
BACKSTOP_SECONDS = 60.0  # after a test's limit, before a test stuck outside Python ends the run [s]
TERM_SECONDS = 5.0  # between SIGTERM and SIGKILL of a process left behind [s]
_PR_SET_CHILD_SUBREAPER = 36
# processes of the test process that outlive any one test on purpose (multiprocessing's helpers)
_LONG_LIVED = ("multiprocessing.resource_tracker", "multiprocessing.forkserver")


def pytest_addoption(parser):
    parser.addini("slow_timeout", "time limit [s] of a test marked slow (the `timeout` ini is the other tests')")


def pytest_configure(config):
    if not config.pluginmanager.hasplugin("timeout"):
        raise pytest.UsageError("the tests need pytest-timeout for their time limits: python3 -m pip install "
                                "'.[test]'")
    _become_subreaper()
    for signum in STOPPED_BY:
        if signal.getsignal(signum) is signal.SIG_DFL:
            signal.signal(signum, _stop_the_run)


STOPPED_BY = (signal.SIGTERM, signal.SIGHUP)  # a CI's time limit, `timeout`, a closed terminal


def _stop_the_run(signum, _frame) -> None:
    """The test run itself is told to stop: every process it started is stopped by PID first (seen: a pytest
    ended by `timeout` left its valgrind run going for 24 minutes), then the signal's default action ends it."""
    stop_processes(list(_descendants().values()))
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def _become_subreaper() -> None:
    """Orphaned descendants are re-parented to this process instead of init, so they can be found and stopped."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)


def limit_of(item) -> float | None:
    """The item's time limit [s]: its own timeout marker, else slow_timeout for slow tests, else `timeout`."""
    marker = item.get_closest_marker("timeout")
    if marker is not None:
        return float(marker.args[0]) if marker.args else float(marker.kwargs["timeout"])
    if item.get_closest_marker(SLOW_MARKER) is not None and item.config.getini("slow_timeout"):
        return float(item.config.getini("slow_timeout"))
    value = item.config.getoption("timeout")
    if value is None:
        value = item.config.getini("timeout")
    return float(value) if value and float(value) > 0 else None


def pytest_collection_modifyitems(config, items):
    """Slow tests without a timeout marker of their own get slow_timeout."""
    slow = config.getini("slow_timeout")
    for item in items:
        if slow and item.get_closest_marker(SLOW_MARKER) and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(float(slow)))


def _is_long_lived(process: psutil.Process) -> bool:
    try:
        command = " ".join(process.cmdline())
    except psutil.Error:
        return False
    return any(name in command for name in _LONG_LIVED)


def _descendants() -> dict[int, psutil.Process]:
    try:
        return {p.pid: p for p in psutil.Process().children(recursive=True)}
    except psutil.Error:
        return {}


def _started_since(before: dict[int, psutil.Process]) -> list[psutil.Process]:
    """Descendants that are not in `before` and do not descend from one that is (a worker that a nanny started
    before the test restarts belongs to the nanny's owner, not to the test)."""
    me = os.getpid()
    found = []
    for pid, process in _descendants().items():
        if pid in before or _is_long_lived(process) or _reaped_if_zombie(process):
            continue
        try:
            ancestors = [p.pid for p in process.parents()]
        except psutil.Error:
            continue
        chain = ancestors[:ancestors.index(me)] if me in ancestors else ancestors
        if not any(a in before for a in chain):
            found.append(process)
    return found


def _reaped_if_zombie(process: psutil.Process) -> bool:
    """True for a process that has exited already (its exit status is collected when it is our child)."""
    try:
        if process.status() != psutil.STATUS_ZOMBIE:
            return False
        process.wait(0)
    except (psutil.Error, ChildProcessError):
        pass
    return True


def stop_processes(processes: list[psutil.Process]) -> list[int]:
    """SIGTERM each (its whole process group when it leads one that is not ours), SIGKILL what is left after
    TERM_SECONDS; returns the PIDs that were stopped."""
    ours = os.getpgrp()
    for sig in (signal.SIGTERM, signal.SIGKILL):
        alive = []
        for process in processes:
            try:
                if not process.is_running() or process.status() == psutil.STATUS_ZOMBIE:
                    continue
                if os.getpgid(process.pid) == process.pid != ours:
                    os.killpg(process.pid, sig)
                else:
                    process.send_signal(sig)
                alive.append(process)
            except (psutil.Error, ProcessLookupError, PermissionError):
                continue
        _, processes = psutil.wait_procs(alive, timeout=TERM_SECONDS if sig == signal.SIGTERM else 10)
        if not processes:
            break
    return [p.pid for p in processes]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    item.stash[_BEFORE_SETUP] = _descendants()
    outcome = yield
    failed = outcome.excinfo is not None
    # processes a fixture started in a setup that went through belong to the fixture (it may be module-scoped)
    item.stash[_BEFORE_CALL] = item.stash[_BEFORE_SETUP] if failed else _descendants()


@pytest.hookimpl(hookwrapper=True, tryfirst=True)  # outermost: the stops below come after pytest-timeout's alarm
def pytest_runtest_protocol(item, nextitem):
    limit = limit_of(item)
    backstop = None
    if limit:
        backstop = threading.Timer(limit + BACKSTOP_SECONDS, _end_the_run, (item, limit))
        backstop.daemon = True
        backstop.start()
    try:
        yield
    finally:
        if backstop is not None:
            backstop.cancel()
    before = item.stash.get(_BEFORE_CALL, None)
    if before is not None:
        left = _started_since(before)
        if left:
            stop_processes(left)
            print(f"\n{item.nodeid}: stopped {len(left)} process(es) it left running: "
                  f"{', '.join(str(p.pid) for p in left)}", file=sys.stderr)


def _end_the_run(item, limit: float) -> None:
    """A test still running BACKSTOP_SECONDS after its limit is stuck where SIGALRM cannot reach it."""
    sys.__stderr__.write(f"\n{item.nodeid}: still running {BACKSTOP_SECONDS:g} s after its {limit:g} s time limit "
                         "(stuck outside Python): its stacks below, its processes stopped, the run ends\n")
    faulthandler.dump_traceback(file=sys.__stderr__, all_threads=True)
    stop_processes(list(_descendants().values()))
    sys.__stderr__.flush()
    os._exit(1)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session):
    """Whatever is still running once every fixture is torn down is stopped too."""
    left = [p for p in _descendants().values() if not _is_long_lived(p)]
    if left:
        stop_processes(left)


_BEFORE_SETUP = pytest.StashKey[dict]()
_BEFORE_CALL = pytest.StashKey[dict]()
