"""An output folder has one writer at a time: a second sweep (or run, paper, check --out) given a folder another
process of this tool writes into is refused in one line (exit 2) naming the folder and its holder, before it
touches anything there, and the first finishes intact. The hold is a lock (cosim.platform.folder_lock), so it
works between PID namespaces and ends when its holder dies, however it dies."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, System
from cosim.platform.folder_lock import LOCK_NAME, FolderInUseError, hold_output_folder
from cosim.sweep.store import read_results

ROOT = Path(__file__).resolve().parents[2]
RUNS = 300

HOLDER = """
import sys, time
from cosim.platform.folder_lock import hold_output_folder
with hold_output_folder(sys.argv[1], sys.argv[2]):
    print("held", flush=True)
    time.sleep(600)
"""


@pytest.fixture
def slow(tmp_path, status_fmu):
    """A sweep of RUNS runs of the C StatusFmu (y = u) that takes a few seconds serially: 10^5 steps each (at 0.5 s
    per run, prepared runs made the whole sweep end before a second process could start)."""
    system = System(components=(Component("s", status_fmu.path, {"fail_at": 10 ** 9, "status_at_fail": 3}),))
    write_ssp(system, tmp_path / "tiny.ssp", name="tiny", stop_time=50.0)
    path = tmp_path / "slow.yaml"
    path.write_text(yaml.safe_dump({
        "name": "slow", "kind": "sweep", "system": "tiny.ssp", "step": {"input": "s.u"}, "batch_size": 10,
        "observe": {"response": "s.y"}, "simulation": {"stop_time": 50.0, "step": 0.0005},
        "parameters": {"grid": {"step.target": {"linspace": {"from": 1.0, "to": 2.0, "count": RUNS}}}},
        "metrics": ["final_error"], "expressions": {"y_final": "final(s.y)"}}))
    return path


def env(**extra) -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), **extra}


def cli(*args, cwd: Path, **extra) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd, env=env(**extra), start_new_session=True)


def stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=60)


def unshare_prefix() -> list[str]:
    probe = subprocess.run(["unshare", "--user", "--pid", "--fork", "--map-root-user", "true"], capture_output=True)
    return ["unshare", "--user", "--pid", "--fork", "--map-root-user", "--kill-child"] if probe.returncode == 0 \
        else []


def test_a_second_sweep_on_the_same_out_is_refused_and_the_first_finishes_intact(slow, tmp_path):
    out = tmp_path / "out"
    first = cli("sweep", slow, "--out", out, "--serial", "--quiet", cwd=tmp_path, PHD_COSIM_SWEEP_FLUSH_SECONDS="0")
    try:
        deadline = time.monotonic() + 120
        while not list((out / "parts").glob("part-*.npz")) and time.monotonic() < deadline and first.poll() is None:
            time.sleep(0.02)
        assert first.poll() is None, "the first sweep ended before the second began: make it longer"
        kept = sorted(p.name for p in (out / "parts").iterdir())
        second = cli("sweep", slow, "--out", out, "--serial", "--quiet", cwd=tmp_path)
        _, err = second.communicate(timeout=120)
        assert first.poll() is None, "the first sweep ended before the second was refused: make it longer"
        assert second.returncode == 2 and len(err.strip().splitlines()) == 1, err
        assert err.startswith(f"phd-cosim sweep: --out {out}: another phd-cosim process is writing into this "
                              f"folder (sweep, pid {first.pid} on "), err
        assert set(kept) <= {p.name for p in (out / "parts").iterdir()}  # nothing of the first's was removed
        _, err = first.communicate(timeout=300)
    finally:
        stop(first)
    assert first.returncode == 0, err
    table = read_results(out)
    assert table["index"].tolist() == list(range(RUNS)) and set(table["status"]) == {"ok"}
    assert np.array_equal(table["y_final"], np.linspace(1.0, 2.0, RUNS))  # y = u, every run the first's own
    assert not (out / LOCK_NAME).exists()  # released and removed at the end
    again = cli("sweep", slow, "--out", out, "--serial", "--quiet", "--resume", cwd=tmp_path)  # the contrast
    assert again.wait(timeout=300) == 0, again.stderr.read()


@pytest.mark.parametrize("command", [["run", "t1_t3_steps"], ["paper"], ["check", "t1_t3_steps.yaml"],
                                     ["sweep", "slow.yaml", "--serial"]])
def test_a_folder_held_from_another_pid_namespace_is_refused_before_any_work(slow, tmp_path, command):
    prefix = unshare_prefix()
    out = tmp_path / "out"
    holder = subprocess.Popen([*prefix, sys.executable, "-c", HOLDER, str(out), "sweep"], stdout=subprocess.PIPE,
                              text=True, env=env(), start_new_session=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        if command[0] == "check":
            from cosim.experiments.loader import DATA

            (tmp_path / command[1]).write_bytes((DATA / command[1]).read_bytes())
        started = time.monotonic()
        run = cli(*command, "--out", out, "--quiet" if command[0] != "check" else "--workers=1", cwd=tmp_path)
        _, err = run.communicate(timeout=120)
        assert run.returncode == 2 and len(err.strip().splitlines()) == 1, err
        assert f"--out {out}: another phd-cosim process is writing into this folder (sweep, pid " in err, err
        assert time.monotonic() - started < 60 and sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
    finally:
        stop(holder)
    deadline = time.monotonic() + 30  # the namespace's last process is reaped just after its unshare
    while True:  # the contrast: its holder killed outright, the folder is free again
        try:
            with hold_output_folder(out, "test"):
                break
        except FolderInUseError:
            assert time.monotonic() < deadline, "the lock of a killed holder was never released"
            time.sleep(0.05)


def test_a_hold_is_refused_in_process_too_and_nests_within_one_process(tmp_path):
    out = tmp_path / "new" / "out"
    with hold_output_folder(out, "sweep"):
        with hold_output_folder(out, "run"):  # `run` on a sweep file: one hold
            assert (out / LOCK_NAME).is_file()
        holder = subprocess.run([sys.executable, "-c", "import sys\nfrom cosim.platform.folder_lock import "
                                 "hold_output_folder\nwith hold_output_folder(sys.argv[1], 'paper'): pass", str(out)],
                                capture_output=True, text=True, env=env(), timeout=120)
        assert holder.returncode == 1 and "FolderInUseError" in holder.stderr and f"pid {os.getpid()}" in holder.stderr
    assert not out.exists()  # made for the hold and left empty: removed with it
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError):
        with hold_output_folder(tmp_path / "file", "sweep"):
            pass
    assert FolderInUseError.__mro__[1] is ValueError


def test_a_refused_sweep_file_leaves_no_output_folder(slow, tmp_path):
    spec = yaml.safe_load(slow.read_text())
    spec["observe"]["response"] = "s.nope"
    slow.write_text(yaml.safe_dump(spec))
    run = cli("sweep", slow, "--out", tmp_path / "out", "--serial", "--quiet", cwd=tmp_path)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 2 and "nope" in err, err
    assert not (tmp_path / "out").exists()


def test_a_sweep_in_another_pid_namespace_keeps_its_workers_folders_while_this_one_cleans(slow, tmp_path):
    """The issue's case: dask workers of a sweep in a container (another PID namespace) sharing /tmp with a
    process here that cleans stale folders all the while; every run of the sweep is ok."""
    from cosim.platform.tool_files import remove_stale_folders

    prefix = unshare_prefix()  # with its own /proc below: dask's nannies look their workers up there
    if not prefix:
        pytest.skip("unshare --user --pid is refused here")
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "out"
    run = subprocess.Popen([*prefix, "--mount-proc", sys.executable, "-m", "cosim.cli", "sweep", str(slow),
                            "--out", str(out), "--workers", "2", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           cwd=tmp_path, env=env(TMPDIR=str(tmpdir)), start_new_session=True)
    removed, seen = [], set()
    try:
        deadline = time.monotonic() + 300
        while run.poll() is None and time.monotonic() < deadline:
            seen |= {p.name for p in tmpdir.glob("phd-cosim-*") if p.is_dir()}
            removed += remove_stale_folders(tmpdir)
            time.sleep(0.01)
        _, err = run.communicate(timeout=300)
    finally:
        stop(run)
    assert run.returncode == 0, err
    assert any(name.startswith("phd-cosim-sweep.") for name in seen), seen  # the workers' folders were there
    assert removed == []
    table = read_results(out)
    assert set(table["status"]) == {"ok"} and np.array_equal(table["y_final"], np.linspace(1.0, 2.0, RUNS))
