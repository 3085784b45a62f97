"""A hard stop (second SIGINT) runs its cleanup on the signal watcher's thread while the main thread may be
creating or finishing an output's temporary: the cleanup must find every temporary that exists, and none may be
created after it. Each scenario runs in its own Python process (the cleanup leaves the process unable to write,
as the os._exit that follows it expects)."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.timeout(60)

PRELUDE = textwrap.dedent("""
    import os, sys, threading, time
    from pathlib import Path
    from cosim.platform import tool_files

    folder = Path(sys.argv[1])
    target = folder / "result.csv"

    def parts():
        return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))
""")

# The main thread is between creating its temporary and registering it when the cleanup starts.
CREATION_IN_PROGRESS = PRELUDE + textwrap.dedent("""
    created, go_on = threading.Event(), threading.Event()
    real = tool_files._new_locked

    def slow_new_locked(*args, **kwargs):
        made = real(*args, **kwargs)
        created.set()
        go_on.wait(5)
        return made

    tool_files._new_locked = slow_new_locked

    def writer():
        with tool_files.atomic_path(target) as temporary:
            time.sleep(30)  # never finishes: the process ends first

    threading.Thread(target=writer, daemon=True).start()
    created.wait(5)
    cleanup = threading.Thread(target=tool_files.remove_own_parts)
    cleanup.start()
    time.sleep(0.3)  # the cleanup now waits for the creation in progress
    before = parts()
    go_on.set()
    cleanup.join(10)
    print(len(before), len(parts()))
    os._exit(0)
""")

# The cleanup ran; the main thread then starts writing another output.
CREATION_AFTER = PRELUDE + textwrap.dedent("""
    tool_files.remove_own_parts()

    def writer():
        with tool_files.atomic_path(target) as temporary:
            Path(temporary).write_text("x")

    threading.Thread(target=writer, daemon=True).start()
    time.sleep(0.5)
    print(len(parts()), target.exists())
    os._exit(0)
""")


def run(script: str, folder) -> list[str]:
    done = subprocess.run([sys.executable, "-c", script, str(folder)], capture_output=True, text=True,
                          timeout=40)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_a_temporary_being_created_when_the_cleanup_starts_is_removed(tmp_path):
    existed, left = run(CREATION_IN_PROGRESS, tmp_path)
    assert existed == "1", "the scenario must catch the temporary created and not yet registered"
    assert left == "0"


def test_no_temporary_is_created_once_the_cleanup_ran(tmp_path):
    left, written = run(CREATION_AFTER, tmp_path)
    assert (left, written) == ("0", "False")


def test_the_check_sees_a_temporary_left_behind(tmp_path):
    """Must-fail case of the counting itself: a temporary the cleanup does not know of is seen."""
    script = PRELUDE + textwrap.dedent("""
        fd = os.open(tool_files.part_name(target), os.O_WRONLY | os.O_CREAT)
        tool_files.remove_own_parts()
        print(len(parts()))
        os._exit(0)
    """)
    assert run(script, tmp_path) == ["1"]
