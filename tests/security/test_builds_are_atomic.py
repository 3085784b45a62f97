"""`phd-cosim build --out D` renames finished FMUs into D: concurrent builds into one folder and builds killed half
way never leave a truncated or mixed FMU there, and the next build removes a killed one's temporary."""
import os
import random
import signal
import time
import zipfile

import pytest
from fmpy.validation import validate_fmu

from conftest import cli_process

NAMES = {"PHDController.fmu", "ArmPlant.fmu", "SignalSource.fmu"}  # build writes all three


def assert_valid_fmus(folder):
    for fmu in folder.glob("*.fmu"):
        with zipfile.ZipFile(fmu) as archive:
            assert archive.testzip() is None, fmu
        assert validate_fmu(str(fmu)) == [], fmu


@pytest.mark.slow
def test_eight_concurrent_builds_into_one_folder_always_leave_valid_fmus(tmp_path):
    out = tmp_path / "fmu"
    for _ in range(10):
        builds = [cli_process("build", "--out", out) for _ in range(8)]
        for build in builds:
            _, err = build.communicate(timeout=600)
            assert build.returncode == 0, err
        assert {p.name for p in out.iterdir()} == NAMES  # no temporary left behind
        assert_valid_fmus(out)


def test_a_build_killed_half_way_leaves_no_truncated_fmu(tmp_path):
    out = tmp_path / "fmu"
    rnd = random.Random(9)
    for _ in range(3):
        build = cli_process("build", "--out", out)
        time.sleep(rnd.uniform(0.2, 1.2))
        os.kill(build.pid, signal.SIGKILL)
        build.communicate(timeout=60)
        assert {p.name for p in out.glob("*.fmu")} <= NAMES if out.exists() else True
        if out.exists():
            assert_valid_fmus(out)
    build = cli_process("build", "--out", out)
    _, err = build.communicate(timeout=600)
    assert build.returncode == 0, err
    assert {p.name for p in out.iterdir()} == NAMES
    assert_valid_fmus(out)


@pytest.mark.slow
@pytest.mark.gcc
def test_concurrent_native_builds_into_one_folder_leave_valid_fmus(tmp_path):
    out = tmp_path / "fmu"
    for _ in range(2):
        builds = [cli_process("build", "--native", "--out", out) for _ in range(6)]
        for build in builds:
            _, err = build.communicate(timeout=600)
            assert build.returncode == 0, err
        assert {p.name for p in out.iterdir()} == {"PHDController_native.fmu", "ArmPlant_native.fmu"}
        assert_valid_fmus(out)
