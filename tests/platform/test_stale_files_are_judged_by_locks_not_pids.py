"""Stale-file cleanup (a write's `.part` temporaries, the temporary folders of extracted FMUs and sweep workers)
decides by locks, never by the pid in a name: a live writer in another PID namespace (a container sharing the
folder or /tmp) keeps its files whatever its pid means here, and a dead writer's files go even when the pid in
their name belongs to a live process (pid reuse)."""
from __future__ import annotations

import fcntl
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.platform.tool_files import (atomic_path, new_temporary_folder, remove_stale_folders, remove_stale_parts,
                                       remove_temporary_folder)

ROOT = Path(__file__).resolve().parents[2]

# a writer: one temporary folder and one atomic write in progress, held until a line arrives on stdin
WRITER = """
import os, sys
from cosim.platform.tool_files import atomic_path, new_temporary_folder
out = sys.argv[1]
folder = new_temporary_folder("fmu")
open(os.path.join(folder, "model.so"), "w").write("binary")
with atomic_path(out) as part:
    with open(part, "w") as f:
        f.write("row\\n" * int(sys.argv[2]))
    print(os.getpid(), part, folder, flush=True)
    sys.stdin.readline()
print("done", flush=True)
"""

# holds an exclusive flock on each path given (as a writer in another namespace would), until killed
HOLDER = """
import fcntl, os, sys, time
fds = [os.open(p, os.O_RDONLY) for p in sys.argv[1:]]
for fd in fds:
    fcntl.flock(fd, fcntl.LOCK_EX)
print("held", flush=True)
time.sleep(600)
"""


def _env(tmpdir: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmpdir)}


def _unshare_works() -> str | None:
    if not shutil.which("unshare"):
        return "no unshare command"
    probe = subprocess.run(["unshare", "--user", "--pid", "--fork", "--map-root-user", "true"],
                           capture_output=True, text=True, timeout=30)
    return None if probe.returncode == 0 else f"unshare --user --pid refused here: {probe.stderr.strip()}"


def _start(argv, tmpdir: Path) -> subprocess.Popen:
    return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=_env(tmpdir),
                            start_new_session=True)


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=60)


def _clean_from_another_process(folder: Path, tmpdir: Path) -> list[str]:
    """What a separate process of this tool (this namespace) removes: parts in `folder`, folders in tmpdir."""
    code = ("import sys; from cosim.platform.tool_files import remove_stale_parts, remove_stale_folders\n"
            "print([str(p) for p in remove_stale_parts(sys.argv[1]) + remove_stale_folders(sys.argv[2])])")
    run = subprocess.run([sys.executable, "-c", code, str(folder), str(tmpdir)], capture_output=True, text=True,
                         env=_env(tmpdir), timeout=120)
    assert run.returncode == 0, run.stderr
    return eval(run.stdout)  # a list of str printed by us


@pytest.mark.parametrize("rows", [3, 200_000])
def test_a_live_writer_in_another_pid_namespace_keeps_its_part_and_folder(tmp_path, rows):
    reason = _unshare_works()
    if reason:
        pytest.skip(reason)
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "results.csv"
    writer = _start(["unshare", "--user", "--pid", "--fork", "--map-root-user", "--kill-child", sys.executable,
                     "-c", WRITER, str(out), str(rows)], tmpdir)
    try:
        inner_pid, part, folder = writer.stdout.readline().split()
        # the contrast: the pid in the names is the writer's pid in its own namespace, not a process of ours
        real = {int(p) for p in subprocess.run(["pgrep", "-s", str(writer.pid)], capture_output=True,
                                               text=True).stdout.split()}
        assert int(inner_pid) not in real and f".{inner_pid}." in Path(part).name and f".{inner_pid}." in folder
        assert Path(part).is_file() and Path(folder).is_dir()
        assert _clean_from_another_process(tmp_path, tmpdir) == []
        first = subprocess.run([sys.executable, "-c", "from cosim.platform.tool_files import temporary_folder\n"
                                "with temporary_folder('ssp') as f: print(f)"], capture_output=True, text=True,
                               env=_env(tmpdir), timeout=120)  # a process's first folder sweeps the stale ones ...
        assert first.returncode == 0, first.stderr
        assert Path(part).is_file() and (Path(folder) / "model.so").read_text() == "binary"  # ... not these
        writer.stdin.write("go\n")
        writer.stdin.flush()
        assert writer.stdout.readline().strip() == "done"
        assert writer.wait(timeout=120) == 0
    finally:
        _stop(writer)
    assert out.read_text() == "row\n" * rows and not Path(part).exists()
    assert not Path(folder).exists() and not Path(folder + ".lock").exists()


def test_a_killed_writer_in_another_namespace_leaves_files_the_next_process_removes(tmp_path):
    reason = _unshare_works()
    if reason:
        pytest.skip(reason)
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    writer = _start(["unshare", "--user", "--pid", "--fork", "--map-root-user", "--kill-child", sys.executable,
                     "-c", WRITER, str(tmp_path / "r.csv"), "5"], tmpdir)
    try:
        _, part, folder = writer.stdout.readline().split()
    finally:
        _stop(writer)  # SIGKILL: nothing in it could clean up
    assert Path(part).is_file() and Path(folder).is_dir()
    removed = _clean_from_another_process(tmp_path, tmpdir)
    assert sorted(removed) == sorted([part, folder])
    assert not Path(folder + ".lock").exists() and not (tmp_path / "r.csv").exists()


def test_a_dead_writers_part_goes_even_when_its_pid_is_now_a_live_process(tmp_path):
    """pid reuse: the name carries the pid of a process that runs (this test's), but no writer holds the file."""
    reused = tmp_path / f".r.csv.phd-cosim.{os.getpid()}.0123abcd.part"
    reused.write_text("half a table")
    live = tmp_path / f".s.csv.phd-cosim.{os.getpid()}.89abcdef.part"
    live.write_text("being written")
    fd = os.open(live, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)  # a writer of this process holds this one
    try:
        assert remove_stale_parts(tmp_path) == [reused]
        assert live.is_file()
    finally:
        os.close(fd)
    assert remove_stale_parts(tmp_path) == [live]  # its writer gone: it goes too


def test_a_live_writers_files_stay_even_when_the_pid_in_their_names_is_dead(tmp_path):
    """A writer in another namespace: the pid in its names is a dead process's here; its locks say it runs."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    part = tmp_path / f".r.npz.phd-cosim.{dead.pid}.0123abcd.part"
    part.write_bytes(b"rows")
    folder = tmp_path / f"phd-cosim-sweep.{dead.pid}.abcdef012345"
    folder.mkdir()
    (folder / "k.fmu").write_bytes(b"fmu")
    lock = Path(f"{folder}.lock")
    lock.write_text("")
    holder = _start([sys.executable, "-c", HOLDER, str(part), str(lock)], tmp_path)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert remove_stale_parts(tmp_path) == [] and remove_stale_folders(tmp_path) == []
        assert part.read_bytes() == b"rows" and (folder / "k.fmu").read_bytes() == b"fmu"
    finally:
        _stop(holder)
    assert remove_stale_parts(tmp_path) == [part] and remove_stale_folders(tmp_path) == [folder]
    assert list(tmp_path.iterdir()) == []


def test_folders_without_a_lock_file_and_other_users_names_are_left_alone(tmp_path):
    """No lock file (an older version's folder, or someone else's name): nothing tells it is dead, so it stays;
    a lock file whose folder is gone is removed when no one holds it."""
    legacy = tmp_path / "phd-cosim-fmu.1.abcdef"
    legacy.mkdir()
    orphan = tmp_path / "phd-cosim-fmu.2.abcdef012345.lock"
    orphan.write_text("")
    other = tmp_path / "phd-cosim-fmu.2.abc.lockx"
    other.write_text("")
    assert remove_stale_folders(tmp_path) == []
    assert legacy.is_dir() and not orphan.exists() and other.exists()


def test_a_forked_child_never_removes_its_parents_temporary_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    folder = new_temporary_folder("fork")
    pid = os.fork()
    if pid == 0:  # the child: its exit-time cleanup must leave the parent's folder
        remove_temporary_folder(folder)
        os._exit(0 if os.path.isdir(folder) else 1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0 and os.path.isdir(folder)
    remove_temporary_folder(folder)
    assert not os.path.exists(folder) and not os.path.exists(folder + ".lock")


def test_an_atomic_write_whose_temporary_is_removed_before_it_is_locked_takes_another_name(tmp_path, monkeypatch):
    """The race between creating a temporary and locking it: a cleaner that removed it in between makes the
    writer take a new one; the write still lands."""
    import cosim.platform.tool_files as tool_files

    real_flock, calls = fcntl.flock, []

    def flock_after_a_cleaner(fd, operation):
        if not calls:
            calls.append(fd)
            os.unlink(os.readlink(f"/proc/self/fd/{fd}"))  # a cleaner got there first
        return real_flock(fd, operation)

    monkeypatch.setattr(tool_files.fcntl, "flock", flock_after_a_cleaner)
    with atomic_path(tmp_path / "r.csv") as part:
        part.write_text("a\n")
    assert calls and (tmp_path / "r.csv").read_text() == "a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r.csv"]
