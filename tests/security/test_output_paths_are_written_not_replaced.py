"""`--out` and every other output: a regular file is replaced atomically (keeping its permissions), a FIFO or a
device is written through and stays what it was, a symbolic link is followed, `-` is standard output, new files get
the umask's permissions, and a writer killed outright leaves no `.part` behind once the next write starts."""
import os
import signal
import stat
import subprocess
import sys
import threading
import zipfile

import numpy as np
import pytest

from cosim.platform.tool_files import atomic_path, output_file, remove_stale_parts
from cosim.formats.results import read_csv, read_npz, write_csv, write_result
from conftest import ROOT, cli_process, write_zip


@pytest.fixture(scope="module")
def loop_ssp(loop_members, tmp_path_factory):
    return write_zip(tmp_path_factory.mktemp("out") / "loop.ssp", loop_members)


def table(n=5):
    return np.array([(i * 0.001, np.sin(i)) for i in range(n)], dtype=[("time", "f8"), ("a.y", "f8")])


def simulate_into(loop_ssp, out, capsys):
    from cosim.cli import main

    code = main(["simulate", str(loop_ssp), "--step", "0.01", "--quiet", "--out", str(out)])
    return code, capsys.readouterr()


def test_a_fifo_given_as_out_is_written_through_and_stays_a_fifo(loop_ssp, tmp_path, capsys):
    fifo = tmp_path / "results.fifo"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()))
    reader.start()
    code, output = simulate_into(loop_ssp, fifo, capsys)
    reader.join(timeout=60)
    assert code == 0, output.err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    lines = received[0].splitlines()
    assert lines[0].startswith("time,") and len(lines) == 1 + 6  # 0 .. 0.05 s at 0.01 s
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.fifo"]


def test_a_character_device_given_as_out_is_written_through_and_stays_a_device(tmp_path):
    device = tmp_path / "null"
    try:
        os.mknod(device, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a private /dev/null
    except (PermissionError, OSError):
        pytest.skip("creating a device node needs CAP_MKNOD")
    write_csv(table(), device)
    with output_file(device, "wb") as f:
        f.write(b"x" * 1000)
    assert stat.S_ISCHR(os.lstat(device).st_mode) and os.lstat(device).st_rdev == os.makedev(1, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]


@pytest.mark.parametrize("exists", [True, False])
def test_a_symlink_given_as_out_is_followed_and_its_target_replaced(loop_ssp, tmp_path, capsys, exists):
    data = tmp_path / "data"
    data.mkdir()
    target = data / "real.csv"
    if exists:
        target.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    code, output = simulate_into(loop_ssp, link, capsys)
    assert code == 0, output.err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert len(read_csv(target)) == 6
    assert sorted(p.name for p in data.iterdir()) == ["real.csv"]


def test_dash_writes_the_csv_to_standard_output_and_nothing_else(loop_ssp, tmp_path):
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "simulate", str(loop_ssp), "--step", "0.01",
                          "--out", "-"], capture_output=True, text=True, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0].startswith("time,") and len(lines) == 7
    assert [float(x) for x in lines[-1].split(",")][0] == 0.05
    assert "6 rows" in run.stderr and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o027, 0o640)])
def test_new_files_get_the_permissions_of_the_umask(loop_ssp, tmp_path, umask, mode):
    export = cli_process("export-ssp", "--out", tmp_path / "loop.ssp", umask=umask)
    runs = [cli_process("simulate", loop_ssp, "--step", "0.01", "--quiet", "--out", tmp_path / f"r.{suffix}",
                        umask=umask) for suffix in ("csv", "npz")]
    for process in [export, *runs]:
        _, err = process.communicate(timeout=300)
        assert process.returncode == 0, err
    for name in ("loop.ssp", "r.csv", "r.npz"):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == mode, name


def test_a_replaced_file_keeps_its_permissions(tmp_path):
    path = tmp_path / "private.csv"
    path.write_text("old\n")
    path.chmod(0o600)
    write_result(table(), path, {})
    assert stat.S_IMODE(path.stat().st_mode) == 0o600 and len(read_csv(path)) == 5
    npz = tmp_path / "r.npz"
    write_result(table(), npz, {"a": 1})
    assert read_npz(npz)[1] == {"a": 1}


def test_a_folder_given_as_out_is_refused_and_left_alone(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(IsADirectoryError, match="is a folder"):
        write_csv(table(), tmp_path / "d")
    assert list((tmp_path / "d").iterdir()) == []


def test_an_exception_or_systemexit_while_writing_leaves_no_part(tmp_path):
    for error in (RuntimeError, SystemExit):
        with pytest.raises(error):
            with atomic_path(tmp_path / "r.csv") as temporary:
                temporary.write_text("time,a\n0.0,")
                raise error("stopped half way")
    assert list(tmp_path.iterdir()) == []


WRITER = """
import sys, time
from cosim.platform.tool_files import output_file
with output_file(sys.argv[1], "w") as f:
    f.write("time,a.y\\n0.0,1.0\\n")
    f.flush()
    print("writing", flush=True)
    time.sleep(600)
"""


def start_writer(path):
    process = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert process.stdout.readline().strip() == "writing"
    return process


def parts(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


def test_a_writer_killed_mid_write_leaves_no_part_at_the_next_start(tmp_path):
    killed = start_writer(tmp_path / "r.csv")
    alive = start_writer(tmp_path / "other.csv")  # a concurrent writer, still running
    try:
        os.kill(killed.pid, signal.SIGKILL)
        killed.wait(timeout=60)
        assert len(parts(tmp_path)) == 2  # SIGKILL: nothing in the process could clean up
        write_csv(table(), tmp_path / "r.csv")  # the next start
        left = parts(tmp_path)
        assert len(left) == 1 and left[0].startswith(".other.csv.phd-cosim.") and f".{alive.pid}." in left[0]
        assert len(read_csv(tmp_path / "r.csv")) == 5 and not (tmp_path / "other.csv").exists()
    finally:
        alive.kill()
        alive.wait(timeout=60)
    assert [p.name for p in remove_stale_parts(tmp_path)] == left
    assert parts(tmp_path) == []


def test_stale_part_cleanup_touches_only_this_tools_names(tmp_path):
    """Only `.NAME.phd-cosim.<dead pid>.<8 hex>.part` files go; anything else that looks similar stays."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    mine = tmp_path / f".r.csv.phd-cosim.{dead.pid}.0123abcd.part"
    others = [tmp_path / name for name in (f"r.csv.phd-cosim.{dead.pid}.0123abcd.part", ".r.csv.part",
                                           f".r.csv.other-tool.{dead.pid}.0123abcd.part", "keep.csv")]
    for path in [mine, *others]:
        path.write_text("x")
    (tmp_path / f".d.phd-cosim.{dead.pid}.0123abcd.part").mkdir()
    assert remove_stale_parts(tmp_path) == [mine]
    assert all(p.exists() for p in others)


def test_an_ssp_written_into_a_fifo_is_a_valid_zip(loop_members, controller_fmu, plant_fmu, tmp_path):
    from cosim.fmus.standard_loop import standard_closed_loop
    from cosim.formats.ssp import write_ssp

    fifo = tmp_path / "loop.fifo"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path, {}, {}), fifo)
    reader.join(timeout=60)
    (tmp_path / "copy.ssp").write_bytes(received[0])
    with zipfile.ZipFile(tmp_path / "copy.ssp") as archive:
        assert archive.testzip() is None and "SystemStructure.ssd" in archive.namelist()
