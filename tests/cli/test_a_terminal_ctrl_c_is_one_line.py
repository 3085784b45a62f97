"""A terminal's Ctrl-C (SIGINT to the whole process group, worker processes included) into the long commands:
exit 130, one line on stderr, no traceback, no process left behind; also while the process pool's workers are
still starting (it was BrokenProcessPool and exit 1: a worker killed by the SIGINT before its initializer ran)."""
from pathlib import Path

import pytest

import yaml

from tests.support.terminal_interrupt import after, children_for, ctrl_c, has_children

ROOT = Path(__file__).resolve().parents[2]


def one_line(stopped, command: str) -> None:
    assert stopped.code == 130, stopped.err
    assert stopped.err.splitlines() == [f"phd-cosim {command}: interrupted by SIGINT"], stopped.err
    assert stopped.left == [], stopped.left


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["workers starting", "running"])
def test_paper(tmp_path, moment):
    # has_children(3): the resource tracker and two pool workers spawned, their initializers not yet run
    when = has_children(3) if moment == "workers starting" else children_for(3, 3.0)
    stopped = ctrl_c(["paper", "--out", tmp_path / "paper", "--workers", "2", "--quiet"], tmp_path, when)
    one_line(stopped, "paper")
    assert len(stopped.children) >= 2, stopped.children


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["workers starting", "running"])
def test_check_with_its_process_pool(tmp_path, moment):
    scenario = tmp_path / "phd_on_my_inertias.yaml"
    data = yaml.safe_load((ROOT / "examples" / "ci" / "phd_on_my_inertias.yaml").read_text())
    data["simulation"]["stop_time"] = 60.0  # runs of seconds each, so that the signal lands while they run
    scenario.write_text(yaml.safe_dump(data))
    when = has_children(3) if moment == "workers starting" else children_for(3, 2.0)
    stopped = ctrl_c(["check", scenario, "--workers", "2"], tmp_path, when)
    one_line(stopped, "check")
    assert len(stopped.children) >= 2, stopped.children


@pytest.mark.slow
def test_simulate_writes_the_rows_so_far_and_says_so(tmp_path, plant_fmu):
    out = tmp_path / "arm.csv"
    stopped = ctrl_c(["simulate", plant_fmu.path, "--stop-time", "1000", "--step", "0.001", "--out", out],
                     tmp_path, after(3.0))
    assert stopped.code == 130, stopped.err
    import re

    from cosim.formats.results import read_csv

    line = re.fullmatch(r"phd-cosim simulate: interrupted by SIGINT at t = (\S+) s; the (\d+) rows recorded before "
                        r"it are written to (.+)\n", stopped.err)
    assert line and line[3] == str(out), stopped.err
    table = read_csv(out)
    assert len(table) == int(line[2]) and table["time"][-1] == float(line[1])  # what the file holds
    assert stopped.left == []
