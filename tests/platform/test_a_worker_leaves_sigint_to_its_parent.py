"""A worker process of the package (cosim.platform.process_pool's initializer) ignores SIGINT, also inside a
stop_on_signals of its own (a sweep scenario run by `paper`'s pool): the terminal's Ctrl-C reaches the whole
process group, and only the parent decides; SIGTERM (the parent's stop) still sets the run's flag."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """
import os, signal, sys, time
from cosim.platform import interrupts
if sys.argv[1] == "worker":
    interrupts.ignore_interrupts_in_worker()
with interrupts.stop_on_signals():
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.2)
    seen_int = interrupts.received()
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(0.2)
    print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN, seen_int, interrupts.received())
print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)
"""


def run(kind: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", SCRIPT, kind], capture_output=True, text=True, timeout=60,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_a_worker_ignores_sigint_inside_its_own_stop_on_signals():
    assert run("worker") == ["True", "None", "15", "True"]


def test_the_main_process_takes_both():  # the must-fail side: the same script outside a worker sees the SIGINT
    assert run("main") == ["False", "2", "2", "False"]
