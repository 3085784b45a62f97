"""A terminal's Ctrl-C as the kernel delivers it: SIGINT to every process of the foreground process group, the
command's worker processes too, not only to its main PID. The command is started in a session of its own
(start_new_session=True) so that os.killpg reaches exactly it and what it started, never the test process."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Interrupted:
    code: int | None
    out: str
    err: str
    children: list[int] = field(default_factory=list)  # descendants alive when the signal was sent
    left: list[int] = field(default_factory=list)      # of them, still alive after the command ended


def environment(tmp: Path, **extra: str) -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
            "TMPDIR": str(tmp), **extra}


def descendants(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.Error:
        return []


def alive(pids) -> list[int]:
    left = []
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                left.append(pid)
        except psutil.Error:
            pass
    return left


def ctrl_c(args, tmp: Path, when, cwd: Path | None = None, env: dict | None = None,
           limit: float = 120.0) -> Interrupted:
    """Run `phd-cosim ARGS` and, once when(process) is true (polled every 10 ms, for at most `limit` s), send
    SIGINT to its whole process group. Returns what it printed, its exit code and which of the processes alive
    at the signal were still alive 2 s after it ended. Everything is stopped by PID on the way out."""
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=cwd or tmp,
                               env=env or environment(tmp), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    children: list[int] = []
    try:
        deadline = time.monotonic() + limit
        while process.poll() is None and time.monotonic() < deadline and not when(process):
            time.sleep(0.01)
        assert process.poll() is None, f"ended before the signal: {process.communicate()}"
        children = [p.pid for p in descendants(process.pid)]
        os.killpg(process.pid, signal.SIGINT)
        out, err = process.communicate(timeout=limit)
        deadline = time.monotonic() + 2.0
        while alive(children) and time.monotonic() < deadline:
            time.sleep(0.05)
        return Interrupted(process.returncode, out, err, children, alive(children))
    finally:
        for pid in [process.pid, *children]:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        if process.poll() is None:
            process.wait(10)


def has_children(count: int):
    """when(): the command has started `count` descendant processes (its workers are starting up)."""
    return lambda process: len(descendants(process.pid)) >= count


def after(seconds: float):
    start = time.monotonic()
    return lambda process: time.monotonic() - start >= seconds


def children_for(count: int, seconds: float):
    """when(): the command has had `count` descendant processes for `seconds` (its workers are running)."""
    since = []

    def when(process) -> bool:
        if not since and len(descendants(process.pid)) >= count:
            since.append(time.monotonic())
        return bool(since) and time.monotonic() - since[0] >= seconds
    return when
