"""A terminal's Ctrl-C (SIGINT to the whole process group: the dask scheduler, nannies and worker processes of the
local cluster too) stops a sweep with exactly one line on stderr: how many rows are kept and the `--resume`
command; exit 130, no traceback from any dask process, no process left. The rows the line counts are those on
disk, and its command runs the rest. It was 77 lines with 5 tracebacks (the workers' KeyboardInterrupt)."""
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from cosim.sweep.store import read_results
from tests.support.terminal_interrupt import ctrl_c, environment, has_children

RUNS = 24
SWEEP = {"name": "ctrl_c", "kind": "sweep", "system": "standard_loop", "fmus": "python",
         "simulation": {"stop_time": 8.0, "step": 0.001},  # 8000 macro steps: about half a second per run
         "parameters": {"grid": {"step.target": [0.5 + 0.1 * i for i in range(RUNS)]}},
         "metrics": ["final_error"], "batch_size": 1}


def kept_on_disk(out) -> int:
    return sum(len(np.load(p)["index"]) for p in (out / "parts").glob("part-*.npz")) if (out / "parts").exists() \
        else 0


def first_part(out):
    return lambda process: bool(list((out / "parts").glob("part-*.npz"))) if (out / "parts").exists() else False


@pytest.mark.slow
@pytest.mark.parametrize("moment", ["workers starting", "mid-sweep"])
def test_ctrl_c_to_the_process_group_is_one_line_with_the_rows_kept_and_the_resume_command(tmp_path, moment):
    path = tmp_path / "ctrl_c.yaml"
    path.write_text(yaml.safe_dump(SWEEP))
    out = tmp_path / "out"
    # the second worker process (after multiprocessing's resource tracker) is being spawned, or a task is done
    when = has_children(3) if moment == "workers starting" else first_part(out)
    env = environment(tmp_path, PHD_COSIM_SWEEP_FLUSH_SECONDS="0")
    stopped = ctrl_c(["sweep", path, "--out", out, "--workers", "2"], tmp_path, when, env=env)
    assert stopped.code == 130, stopped.err
    lines = stopped.err.splitlines()
    assert len(lines) == 1, stopped.err  # no traceback, no dask log line
    kept = kept_on_disk(out)
    command = f"phd-cosim sweep {path} --out {out} --resume --workers 2"
    assert lines[0] == (f"phd-cosim sweep: interrupted by SIGINT: {kept} of {RUNS} rows are kept in {out}; "
                        f"`{command}` runs the other {RUNS - kept}"), lines[0]
    assert len(stopped.children) >= 2, stopped.children  # the signal did reach worker processes
    assert stopped.left == [], stopped.left
    if moment == "mid-sweep":
        assert 0 < kept < RUNS, kept
    # the command the line gives completes the sweep, running only what is missing
    argv = re.match(r"phd-cosim (.*)", command)[1].split()
    resumed = subprocess.run([sys.executable, "-m", "cosim.cli", *argv], env=env, cwd=tmp_path,
                             capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{RUNS - kept} run now, {kept} already done" in resumed.stdout, resumed.stdout
    table = read_results(out)
    assert table["index"].tolist() == list(range(RUNS)) and set(table["status"]) == {"ok"}, table["error"]


@pytest.mark.slow
def test_ctrl_c_into_a_serial_sweep_is_the_same_one_line(tmp_path):
    path = tmp_path / "ctrl_c.yaml"
    path.write_text(yaml.safe_dump(SWEEP))
    out = tmp_path / "out"
    env = environment(tmp_path, PHD_COSIM_SWEEP_FLUSH_SECONDS="0")
    stopped = ctrl_c(["sweep", path, "--out", out, "--serial"], tmp_path, first_part(out), env=env)
    assert stopped.code == 130, stopped.err
    kept = kept_on_disk(out)
    assert 0 < kept < RUNS
    assert stopped.err.splitlines() == [
        f"phd-cosim sweep: interrupted by SIGINT: {kept} of {RUNS} rows are kept in {out}; "
        f"`phd-cosim sweep {path} --out {out} --resume --serial` runs the other {RUNS - kept}"], stopped.err
