"""SIGINT and SIGTERM stop `simulate`, `run` and `paper` at the next macro-step boundary: exit 130 / 143, the rows
so far written completely (atomically), no .part file, no temporary folder left, no warning printed. A second
SIGINT within a second stops at once. SimulationConfig.timeout / --timeout stops a slow run between steps."""
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cosim.master.execution import RunTimeout, SimulationConfig, simulate
from cosim.master.observers import Observer
from cosim.platform.interrupts import Interrupted
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, System
from tests.support.plain_fmus import build_plain_fmu

ROOT = Path(__file__).resolve().parents[2]

SLOW = '''
import time

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class SlowCounter(Fmi2Slave):
    """Every doStep sleeps 50 ms; x counts the steps."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        time.sleep(0.05)
        self.x += 1.0
        return True
'''


@pytest.fixture(scope="module")
def long_loop(tmp_path_factory, controller_fmu, plant_fmu):
    """The standard loop for 1000 s: minutes of stepping, so every interrupt lands inside the run."""
    return write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1.0}),
                     tmp_path_factory.mktemp("long") / "long.ssp", stop_time=1000.0)


@pytest.fixture(scope="module")
def slow_fmu(tmp_path_factory):
    return build_plain_fmu(tmp_path_factory.mktemp("slow"), "plain_slow_counter", SLOW)


def start(args, folder: Path) -> tuple[subprocess.Popen, Path]:
    """`python -m cosim.cli ARGS` in `folder` with its own TMPDIR, so leftovers can be counted."""
    temporary = folder / "tmp"
    temporary.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "TMPDIR": str(temporary), "PYTHONPATH": os.pathsep.join([str(ROOT),
                                                                                  os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=folder, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return process, temporary


def finish(process: subprocess.Popen) -> tuple[int, str]:
    try:
        _, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
    return process.returncode, err


def assert_complete_csv(path: Path, first_columns=("time",)) -> int:
    """Every line has every field and parses as a float; time increases by the step. Returns the row count."""
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    assert tuple(names[:len(first_columns)]) == first_columns
    table = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert table.shape[1] == len(names) and np.all(np.isfinite(table))
    assert np.allclose(np.diff(table[:, 0]), 1e-3, rtol=0, atol=1e-9)
    return len(table)


def assert_nothing_left(folder: Path, temporary: Path) -> None:
    assert not list(folder.rglob("*.part")), list(folder.rglob("*.part"))
    assert not list(temporary.iterdir()), list(temporary.iterdir())


def interrupt_simulate(long_loop, folder: Path, signum: int, delay: float) -> tuple[int, str]:
    process, temporary = start(["simulate", long_loop, "--step", "1e-3", "--out", "r.csv", "--quiet"], folder)
    time.sleep(delay)
    os.kill(process.pid, signum)
    code, err = finish(process)
    if (folder / "r.csv").exists():
        assert_complete_csv(folder / "r.csv")
    assert_nothing_left(folder, temporary)
    return code, err


@pytest.mark.slow
def test_thirty_sigints_at_random_times_into_simulate_all_exit_130(long_loop, tmp_path):
    rng = random.Random(10)
    for k in range(30):
        code, err = interrupt_simulate(long_loop, tmp_path / f"run{k}", signal.SIGINT, rng.uniform(0.5, 2.0))
        assert code == 130, (k, code, err)
        assert "interrupted by SIGINT" in err and "Warning" not in err and "Traceback" not in err, err


@pytest.mark.slow
def test_five_sigterms_into_simulate_all_exit_143(long_loop, tmp_path):
    rng = random.Random(143)
    for k in range(5):
        code, err = interrupt_simulate(long_loop, tmp_path / f"run{k}", signal.SIGTERM, rng.uniform(0.5, 2.0))
        assert code == 143, (k, code, err)
        assert "interrupted by SIGTERM" in err, err


def test_an_interrupted_run_keeps_the_rows_up_to_the_step_boundary(long_loop, tmp_path):
    code, err = interrupt_simulate(long_loop, tmp_path, signal.SIGINT, 2.5)
    assert code == 130, err
    rows = assert_complete_csv(tmp_path / "r.csv")
    # `--out r.csv` was made absolute before any FMU ran (an FMU's chdir cannot move it): the message names it so
    assert f"the {rows} rows recorded before it are written to {tmp_path / 'r.csv'}" in err, err
    assert len(err.splitlines()) == 1, err
    import re

    from cosim.formats.results import read_csv

    stopped_at = float(re.search(r"interrupted by SIGINT at t = (\S+) s", err)[1])
    assert stopped_at == read_csv(tmp_path / "r.csv")["time"][-1], err  # the boundary the last row holds


def has_loaded(pid: int, library: str) -> bool:
    """Whether a shared object whose path contains `library` is mapped into the process."""
    try:
        with open(f"/proc/{pid}/maps") as f:
            return any(library in line for line in f)
    except OSError:
        return False


def sigint_delivered_and_caught(pid: int) -> bool:
    """Whether no SIGINT is pending for the process and its handler is installed (/proc/PID/status: ShdPnd,
    SigPnd, SigCgt): the first signal was taken and the hard-stop watcher has made the one-shot handler again."""
    bit = 1 << (signal.SIGINT - 1)
    try:
        with open(f"/proc/{pid}/status") as f:
            masks = {k: int(v, 16) for k, v in (line.split(":\t") for line in f if line[:6] in
                                                 ("ShdPnd", "SigPnd", "SigCgt"))}
    except (OSError, ValueError):
        return True  # gone: nothing to wait for
    return not (masks.get("ShdPnd", 0) | masks.get("SigPnd", 0)) & bit and bool(masks.get("SigCgt", 0) & bit)


def test_a_second_sigint_within_a_second_stops_at_once(long_loop, tmp_path):
    """Both signals come while the run steps: after numba's import (a C extension's start-up holds the GIL, and
    the handlers are one-shot at the C level, so a second SIGINT then meets the default action: exit -2, seen on a
    loaded machine when the signals came at a fixed 2 s). The second comes once the first was taken and the
    watcher made the handler one-shot again: a fixed 20 ms gap met the default action too on a busy machine (the
    watcher thread not yet scheduled), which is the one-shot design's purpose when the GIL is held, not this case."""
    process, temporary = start(["simulate", long_loop, "--step", "1e-3", "--out", "r.csv", "--quiet"], tmp_path)
    deadline = time.monotonic() + 60
    while process.poll() is None and not has_loaded(process.pid, "numba/_dispatcher") and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    os.kill(process.pid, signal.SIGINT)
    time.sleep(0.02)
    deadline = time.monotonic() + 1.0  # "within a second"
    while process.poll() is None and not sigint_delivered_and_caught(process.pid) and time.monotonic() < deadline:
        time.sleep(0.002)
    if process.poll() is None:
        os.kill(process.pid, signal.SIGINT)
    code, err = finish(process)
    assert code == 130, err
    assert_nothing_left(tmp_path, temporary)


@pytest.mark.slow
@pytest.mark.parametrize("command", ["paper", "run"])
def test_interrupting_paper_and_run_exits_130_without_warnings(command, tmp_path):
    rng = random.Random(5 if command == "paper" else 6)
    for k in range(5 if command == "paper" else 2):
        folder = tmp_path / f"{command}{k}"
        args = ["paper", "--out", "out"] if command == "paper" else ["run", "t4_stability", "--out", "out"]
        process, temporary = start(args, folder)
        time.sleep(rng.uniform(0.3, 6.0) if command == "paper" else rng.uniform(0.3, 1.5))  # `run t4_stability`
        os.kill(process.pid, signal.SIGINT)                      # takes 3-5 s now: a later signal found it done
        code, err = finish(process)
        assert code == 130, (k, code, err)
        assert "warning" not in err.lower() and "Traceback" not in err and "leaked" not in err, err
        assert_nothing_left(folder, temporary)


def test_a_sigint_in_library_use_raises_interrupted_with_the_rows(controller_fmu, plant_fmu):
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1.0})
    sent = []

    def interrupt_once(steps: int, t: float) -> None:  # after 2000 steps, whatever the machine's load
        if not sent:
            sent.append(steps)
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(Interrupted) as caught:
        simulate(system, SimulationConfig(stop_time=1000.0, step=1e-3, progress=False),
                 observers=[Observer(2000, interrupt_once)])
    rows = caught.value.result
    assert sent == [2000] and len(rows) >= 2001
    assert caught.value.exit_code == 130 and 1 < len(rows) < 10 ** 6
    assert np.allclose(np.diff(rows["time"]), 1e-3, rtol=0, atol=1e-9) and np.all(np.isfinite(rows["plant.q"]))
    assert caught.value.time == pytest.approx(rows["time"][-1], abs=1e-12)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert len(simulate(system, SimulationConfig(stop_time=0.01, step=1e-3))) == 11  # the next run is not stopped


def test_a_timeout_stops_a_slow_fmu_between_steps_naming_it(slow_fmu, tmp_path):
    """Each step sleeps 50 ms; 1000 s at 10 ms would take 5000 s. The limit stops it after about 2 s (40 steps)."""
    system = System(components=(Component("slow", slow_fmu),), record=("slow.x",))
    with pytest.raises(RunTimeout, match="wall-clock limit of 2 s while component 'slow' was stepping") as caught:
        simulate(system, SimulationConfig(stop_time=1000.0, step=0.01, timeout=2.0))
    rows = caught.value.result
    assert 1 < len(rows) < 10 ** 5 and np.array_equal(rows["slow.x"], np.arange(len(rows)))
    ssp = write_ssp(system, tmp_path / "slow.ssp", stop_time=1000.0)
    process, temporary = start(["simulate", ssp, "--step", "0.01", "--timeout", "2", "--out", "r.csv"], tmp_path)
    code, err = finish(process)
    assert code == 1 and "wall-clock limit of 2 s while component 'slow' was stepping" in err, err
    assert_nothing_left(tmp_path, temporary)


@pytest.mark.parametrize("value, message", [("sea_wn=1e9", "sea_wn = 1000000000.0 rad/s"),
                                            ("mgl=1e300", "mgl = 1e+300 N.m with J = 0.187 kg.m2")])
def test_parameters_that_need_too_many_substeps_are_refused_at_the_first_step(controller_fmu, plant_fmu, value,
                                                                              message):
    from cosim.master.execution import PartialResultError

    name, number = value.split("=")
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1.0},
                                  {name: float(number), "q0": 1.0})
    with pytest.raises(PartialResultError) as caught:
        simulate(system, SimulationConfig(stop_time=1.0, step=1e-3))
    text = str(caught.value)
    assert text.startswith("plant: fmi2DoStep returned Fatal at t = 0.0 s") and message in text, text
    assert "RK4 substeps in a 0.001 s step; at most 10000 are allowed" in text, text
    assert len(caught.value.result) == 1
