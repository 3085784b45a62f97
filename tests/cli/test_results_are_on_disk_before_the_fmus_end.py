"""The rows of a run are on disk before any FMU code runs at its end: an FMU that crashes (SIGSEGV) in fmi2Terminate
or fmi2FreeInstance costs no row, one that hangs there is waited for PHD_COSIM_END_SECONDS, then the command says
so in one line and exits 1, rows kept. Also for a run that failed mid-way, for both loops (the master's simulate
with `keep`), and for a serial sweep. The FMU is our C EndFmu (y = time); that it really crashes or hangs at its
end is shown by fmpy (the must-fail case), the rows are checked against the closed form y = t."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from cosim.formats.results import read_csv

ROOT = Path(__file__).resolve().parents[2]
LIMIT = 90.0  # [s] no subprocess here may take longer
MODES = {"crash in fmi2Terminate": 1, "hang in fmi2Terminate": 2, "crash in fmi2FreeInstance": 3,
         "hang in fmi2FreeInstance": 4}


def _run(args, env_extra=None, limit=LIMIT) -> tuple[int, str, str, float]:
    """(return code, stdout, stderr, seconds) of `args` in a subprocess of this worktree's code; stopped by PID
    (SIGKILL) when it passes `limit`."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PHD_COSIM_END_SECONDS": "1", **(env_extra or {})}
    start = time.monotonic()
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        out, err = process.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        os.kill(process.pid, signal.SIGKILL)
        out, err = process.communicate()
        pytest.fail(f"{args} did not end within {limit} s: {err[-500:]}")
    return process.returncode, out, err, time.monotonic() - start


def _expect_rows(path: Path, last_time: float) -> None:
    """The CSV holds t = 0, 0.1, ... last_time and y = t (EndFmu's closed form)."""
    rows = read_csv(path)
    expected = np.round(np.arange(0, round(last_time / 0.1) + 1) * 0.1, 12)
    assert np.allclose(rows["time"], expected), rows["time"]
    assert np.allclose(rows["EndFmu.y"], expected)


@pytest.mark.parametrize("mode", MODES, ids=str)
def test_simulate_keeps_every_row_when_the_fmu_end_crashes_or_hangs(end_fmu, tmp_path, mode):
    out = tmp_path / "rows.csv"
    code, _, err, seconds = _run([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--set",
                                  f"end_mode={MODES[mode]}", "--out", out, "--quiet"])
    _expect_rows(out, 1.0)
    if mode.startswith("crash"):
        assert code == -signal.SIGSEGV, (code, err)
    else:
        call = mode.split()[-1]
        lines = err.strip().splitlines()
        assert code == 1 and len(lines) == 1, (code, err)
        assert f"did not return from {call} within 1 s" in lines[0] and "results are kept" in lines[0]
        assert seconds < 30


@pytest.mark.parametrize("mode", ["crash in fmi2FreeInstance", "hang in fmi2FreeInstance"])
def test_simulate_keeps_the_rows_of_a_failed_run_when_the_fmu_end_crashes_or_hangs(end_fmu, tmp_path, mode):
    """fmi2Error at t = 0.6 s: no fmi2Terminate may follow, but fmi2FreeInstance does (and misbehaves)."""
    out = tmp_path / "rows.csv"
    code, _, err, _ = _run([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--set",
                            f"end_mode={MODES[mode]}", "--set", "fail_at=0.55", "--out", out, "--quiet"])
    _expect_rows(out, 0.5)
    assert code == (-signal.SIGSEGV if mode.startswith("crash") else 1), (code, err)


def test_simulate_of_a_well_behaved_end_exits_0_with_the_same_rows(end_fmu, tmp_path):
    """The contrast: end_mode = 0 ends quickly and cleanly."""
    out = tmp_path / "rows.csv"
    code, _, err, seconds = _run([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--out", out,
                                  "--quiet"])
    assert code == 0 and err == "", err
    _expect_rows(out, 1.0)


@pytest.mark.parametrize("mode", [1, 3], ids=["terminate", "freeInstance"])
def test_the_test_fmu_really_crashes_at_its_end_in_fmpy(end_fmu, tmp_path, mode):
    """The must-fail case: fmpy, which keeps nothing before the end, dies with SIGSEGV on this FMU."""
    script = (f"from fmpy import simulate_fmu\nsimulate_fmu({str(end_fmu.path)!r}, stop_time=1.0, step_size=0.1, "
              f"start_values={{'end_mode': {mode}}})\nprint('survived')")
    code, out, _, _ = _run([sys.executable, "-c", script])
    assert code == -signal.SIGSEGV and "survived" not in out


MASTER_RUN = '''
import sys
import numpy as np
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.instance_end import stuck
from cosim.master.system import Component, System

fmu, mode, loop, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
system = System(components=(Component("EndFmu", fmu, {"end_mode": mode}),))
def keep(rows, error):
    np.save(out, np.column_stack([rows["time"], rows["EndFmu.y"]]))
simulate(system, SimulationConfig(stop_time=1.0, step=0.1, loop=loop, progress=False), keep=keep)
print("stuck:", len(stuck()), flush=True)
import os; os._exit(0)
'''


@pytest.mark.parametrize("loop", ["python", "compiled"])
@pytest.mark.parametrize("mode", MODES, ids=str)
def test_both_loops_hand_the_rows_over_before_the_fmu_end(end_fmu, tmp_path, loop, mode):
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(MASTER_RUN))
    out = tmp_path / "rows.npy"
    code, stdout, err, seconds = _run([sys.executable, script, end_fmu.path, str(MODES[mode]), loop, out])
    rows = np.load(out)
    assert np.allclose(rows[:, 0], np.arange(11) * 0.1) and np.allclose(rows[:, 1], rows[:, 0])
    if mode.startswith("crash"):
        assert code == -signal.SIGSEGV, err
    else:  # the run returned after the bound, the stuck end listed
        assert code == 0 and "stuck: 1" in stdout, (code, stdout, err)
        assert seconds < 30


@pytest.mark.parametrize("value", ["abc", "0", "-1", "inf", "nan"])
def test_a_bad_end_bound_is_one_line_before_any_run(end_fmu, tmp_path, value):
    out = tmp_path / "rows.csv"
    code, _, err, _ = _run([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--out", out],
                           {"PHD_COSIM_END_SECONDS": value})
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"PHD_COSIM_END_SECONDS = {value!r} is not allowed" in err and not out.exists()


def test_dry_runs_before_any_run_keep_at_most_a_few_instances_waiting(end_fmu):
    """Deferred ends (a dry run's) are bounded in number: beyond MAX_DEFERRED the oldest end at once."""
    from cosim.master import instance_end
    from cosim.master.dry_run import dry_initialize
    from cosim.master.system import Component, System

    instance_end.end_deferred()
    for _ in range(instance_end.MAX_DEFERRED + 5):
        dry_initialize(System(components=(Component("e", end_fmu.path, {}),)))
    assert len(instance_end._DEFERRED) == instance_end.MAX_DEFERRED
    assert instance_end.end_deferred() == [] and instance_end._DEFERRED == []


def test_the_ssp_command_writes_its_ssp_before_a_dry_run_instance_ends(end_fmu, tmp_path):
    """`ssp` initializes each FMU once (dry run) and writes the SSP before that instance ends, here in a crash."""
    import zipfile

    (tmp_path / "ex.yaml").write_text(f"components:\n  e: {{fmu: {end_fmu.path}, start: {{end_mode: 1}}}}\n"
                                      "experiment: {stop_time: 1.0, step: 0.1}\n")
    code, _, err, _ = _run([sys.executable, "-m", "cosim.cli", "ssp", tmp_path / "ex.yaml", "--out",
                            tmp_path / "ex.ssp"])
    assert code == -signal.SIGSEGV, err
    with zipfile.ZipFile(tmp_path / "ex.ssp") as ssp:
        assert ssp.testzip() is None and "SystemStructure.ssd" in ssp.namelist()


def test_simulate_to_standard_output_sends_every_row_before_the_fmu_end_crashes(end_fmu):
    code, out, err, _ = _run([sys.executable, "-m", "cosim.cli", "simulate", end_fmu.path, "--set", "end_mode=1",
                              "--out", "-", "--quiet"])
    assert code == -signal.SIGSEGV, err
    lines = out.strip().splitlines()
    assert len(lines) == 12 and lines[0].startswith("time") and lines[-1].startswith("1")


PY_END = '''
import os
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {name}(Fmi2Slave):
    """y = time; its fmi2Terminate {what}."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = current_time + step_size
        return True

    def terminate(self):
        {action}
'''


@pytest.mark.parametrize("name, what, action, code", [
    ("PySegvAtEnd", "crashes", "os.kill(os.getpid(), 11)", -signal.SIGSEGV),
    ("PyExitAtEnd", "ends the process with status 0", "os._exit(0)", 0)])
def test_a_pythonfmu_fmu_that_dies_in_its_terminate_costs_no_row(tmp_path, name, what, action, code):
    """With instance reuse on (the default): the start-value check's instance used to be terminated (and reset for
    reuse) before the run, so the FMU died before any row existed (no file; with os._exit(0) even exit 0)."""
    from tests.support.plain_fmus import build_plain_fmu

    fmu = build_plain_fmu(tmp_path / "fmu", name, PY_END.format(name=name, what=what, action=action))
    out = tmp_path / "rows.csv"
    got, _, err, _ = _run([sys.executable, "-m", "cosim.cli", "simulate", fmu, "--stop-time", "1", "--step", "0.1",
                           "--out", out, "--quiet"])
    assert got == code, (got, err)
    rows = read_csv(out)
    assert np.allclose(rows["time"], np.arange(11) * 0.1) and np.allclose(rows[f"{name}.y"], rows["time"])
