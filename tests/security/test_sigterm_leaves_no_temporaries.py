"""SIGTERM at any moment of `build`, `export-ssp` or `simulate` leaves no temporary folder and no `.part` file:
the command unwinds (exit 143) and removes them on the way out, and the files under their final names are
complete."""
import os
import random
import signal
import time
import zipfile

import pytest

from conftest import cli_process, write_zip


def terminate_after(process, delay: float, tmpdir=None) -> tuple[int, str, bool]:
    """SIGTERM `delay` s after the process made its first temporary folder in `tmpdir` (or after it started):
    (exit code, stderr, whether the signal was sent before the process had ended)."""
    deadline = time.monotonic() + 60
    while tmpdir is not None and not leftovers(tmpdir) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(delay)
    sent = process.poll() is None
    if sent:
        os.kill(process.pid, signal.SIGTERM)
    try:
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    return process.returncode, err, sent


def leftovers(*folders) -> list[str]:
    return [p.name for folder in folders for p in folder.iterdir()
            if p.name.startswith("phd-cosim-") or p.name.endswith(".part")]


@pytest.mark.parametrize("seed", range(3))
def test_sigterm_during_build_or_export_removes_every_temporary(tmp_path, seed):
    rnd = random.Random(seed)
    tmpdir, out = tmp_path / "tmp", tmp_path / "out"
    tmpdir.mkdir()
    env, interrupted = {"TMPDIR": str(tmpdir)}, []
    for args in (("build", "--out", out), ("export-ssp", "--out", out / "loop.ssp")):
        code, err, sent = terminate_after(cli_process(*args, env=env), rnd.uniform(0.0, 0.05), tmpdir)
        assert code in ((0, 143, -signal.SIGTERM) if sent else (0,)), err  # the signal came as it was exiting
        interrupted.append(code == 143)
        if code == 143:
            assert err.strip().endswith("interrupted by SIGTERM") and err.count("\n") == 1, err
        assert leftovers(tmpdir) == [] and (not out.exists() or leftovers(out) == [])
        for archive in out.glob("*.*") if out.exists() else ():
            with zipfile.ZipFile(archive) as z:
                assert z.testzip() is None, archive
    assert any(interrupted), "no run was interrupted: the test checked nothing"


def test_sigterm_during_simulate_removes_the_extracted_ssp(loop_members, tmp_path):
    ssd = loop_members["SystemStructure.ssd"]
    assert b'stopTime="0.05"' in ssd
    ssp = write_zip(tmp_path / "long.ssp", {**loop_members,
                                            "SystemStructure.ssd": ssd.replace(b'stopTime="0.05"', b'stopTime="1000.0"')})
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    run = cli_process("simulate", ssp, "--step", "0.001", "--quiet", "--out", tmp_path / "r.csv",
                      env={"TMPDIR": str(tmpdir)})
    deadline = time.monotonic() + 60
    while len(leftovers(tmpdir)) < 2 and time.monotonic() < deadline:  # the SSP folder and an extracted FMU
        time.sleep(0.05)
    assert len(leftovers(tmpdir)) >= 2
    code, err, sent = terminate_after(run, 0.5)
    assert sent and code == 143, err
    assert leftovers(tmpdir) == [] and leftovers(tmp_path) == []
