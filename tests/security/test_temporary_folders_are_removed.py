"""Temporary folders (SSP contents, extracted FMUs, build staging) are removed however a command ends, and those
of a process killed outright are removed by the next one, never those of a process still running."""
import os
import signal
import subprocess
import sys

import pytest

from cosim.formats.ssp import SspError, read_ssp
from conftest import ROOT, cli_process, write_zip

HOLDER = """
import sys, time
from cosim.platform.tool_files import new_temporary_folder
print(new_temporary_folder("ssp"), flush=True)
time.sleep(600)
"""


def child(code, tmpdir):
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmpdir)})


def test_a_refused_ssp_leaves_nothing_extracted_in_the_callers_folder(loop_members, tmp_path):
    members = dict(loop_members)
    ssd = members["SystemStructure.ssd"]
    members["SystemStructure.ssd"] = ssd.replace(b'endConnector="q"', b'endConnector="angle"', 1)
    ssp = write_zip(tmp_path / "bad.ssp", members)  # refused after both FMUs were extracted
    with pytest.raises(SspError, match="angle"):
        read_ssp(ssp, tmp_path / "fmus")
    assert list((tmp_path / "fmus").iterdir()) == []


@pytest.mark.parametrize("ok", [True, False])
def test_simulate_leaves_no_temporary_folder_whether_it_succeeds_or_is_refused(loop_members, tmp_path, ok):
    members = dict(loop_members)
    if not ok:
        members["SystemStructure.ssd"] = members["SystemStructure.ssd"].replace(b'endConnector="q"',
                                                                                b'endConnector="angle"', 1)
    ssp = write_zip(tmp_path / "loop.ssp", members)
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    run = cli_process("simulate", ssp, "--step", "0.01", "--quiet", "--out", tmp_path / "r.csv",
                      env={"TMPDIR": str(tmpdir)})
    _, err = run.communicate(timeout=300)
    assert run.returncode == (0 if ok else 2), err
    assert list(tmpdir.iterdir()) == []


def test_the_folders_of_a_killed_process_are_removed_by_the_next_one(tmp_path):
    killed, alive = child(HOLDER, tmp_path), child(HOLDER, tmp_path)
    try:
        killed_folder, alive_folder = killed.stdout.readline().strip(), alive.stdout.readline().strip()
        (open(os.path.join(killed_folder, "ArmPlant.fmu"), "w")).close()
        os.kill(killed.pid, signal.SIGKILL)
        killed.wait(timeout=60)
        assert os.path.isdir(killed_folder)
        nxt = subprocess.run([sys.executable, "-c", "from cosim.platform.tool_files import temporary_folder\n"
                              "with temporary_folder('ssp') as f: print(f)"], capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp_path)})
        assert nxt.returncode == 0, nxt.stderr
        assert not os.path.exists(killed_folder) and os.path.isdir(alive_folder)
        assert not os.path.exists(nxt.stdout.strip())
    finally:
        alive.kill()
        alive.wait(timeout=60)
    left = os.path.basename(alive_folder)
    assert sorted(p.name for p in tmp_path.iterdir()) == [left, f"{left}.lock"]  # killed outright: its lock is free
    from cosim.platform.tool_files import remove_stale_folders

    assert remove_stale_folders(tmp_path) == [tmp_path / left] and list(tmp_path.iterdir()) == []
