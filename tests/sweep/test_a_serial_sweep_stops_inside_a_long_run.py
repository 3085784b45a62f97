"""SIGINT / SIGTERM into a serial sweep stop the run in progress at its next macro step (it was only noticed
after the run, and a run can be long: 1e12 s once ran on after every signal), exit 130 / 143, record no row for
the stopped run and keep the rows of the runs before it."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]

LONG = {"name": "long", "kind": "sweep", "system": "standard_loop", "fmus": "python",
        "simulation": {"stop_time": 1000.0, "step": 0.001},  # 10^6 macro steps: tens of seconds per run
        "parameters": {"grid": {"plant.J": [0.2, 0.3, 0.4]}}, "metrics": ["overshoot_pct"]}


@pytest.mark.slow
@pytest.mark.parametrize("signum,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_in_progress_and_records_no_row_for_it(tmp_path, signum, code):
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(LONG))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "TMPDIR": str(tmp_path)}
    run = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(out), "--serial",
                            "--quiet"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "sweep.json").exists() and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # inside the first run (FMUs built, the sweep's store opened)
        run.send_signal(signum)
        _, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == code, err
    assert "Traceback" not in err, err
    parts = list((out / "parts").glob("part-*.npz")) if (out / "parts").exists() else []
    assert parts == []  # the first run was stopped, not finished and recorded (as it was before)


def test_a_sweep_whose_every_run_failed_exits_1_naming_the_first_error(tmp_path):
    """A failed run is a row and the sweep goes on (exit 0 when some ran); when every run failed the sweep
    still writes its table, then exits 1 with the first error, so a script notices."""
    data = {**LONG, "fmus": "auto", "simulation": {"stop_time": 0.1, "step": 0.001}, "settle": {"window": 0.05},
            "parameters": {"grid": {"step.target": [1e308, 1.0]}}}
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "TMPDIR": str(tmp_path)}

    def sweep(name: str, targets: list) -> subprocess.CompletedProcess:
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump({**data, "parameters": {"grid": {"step.target": targets}}}))
        return subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(tmp_path / name),
                               "--serial", "--quiet"], env=env, capture_output=True, text=True, timeout=300)

    some = sweep("some", [1e308, 1.0])  # the first run's torque overflows to NaN, the second runs
    assert some.returncode == 0, some.stderr
    every = sweep("every", [1e308, -1e308])
    assert every.returncode == 1, every.stderr
    line = every.stderr.strip()
    assert "\n" not in line and "every run failed" in line and "is NaN at t = " in line, line
    assert (tmp_path / "every" / "results.csv").read_text().count(",failed,") == 2
