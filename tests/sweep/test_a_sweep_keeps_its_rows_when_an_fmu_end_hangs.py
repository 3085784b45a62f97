"""A sweep whose FMU hangs in fmi2Terminate after its runs (a plain pythonfmu FMU built here, `terminate` sleeping
for one parameter value) keeps every row: each run's row is computed before its instances end, the end is waited
for PHD_COSIM_END_SECONDS, and the command then says so in one line and exits 1 with results.csv written (serial),
or the sweep completes (dask: the worker's stuck thread costs no row). The rows are checked against their closed
form (y_final = the step target); the contrast sweep without the hang exits 0."""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, System
from cosim.sweep.store import read_results

ROOT = Path(__file__).resolve().parents[2]

HANGER = '''
import time
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Hanger(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.hang = 0.0, 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("hang", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    getter=lambda: self.u))

    def do_step(self, current_time, step_size):
        return True

    def terminate(self):
        while self.hang == 1.0:
            time.sleep(1000)
'''


def _sweep_file(tmp_path: Path, hang: list) -> Path:
    (tmp_path / "hanger.py").write_text(HANGER)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(tmp_path / "hanger.py"), "-d",
                    str(tmp_path)], check=True, capture_output=True)
    write_ssp(System(components=(Component("h", tmp_path / "Hanger.fmu", {}),)), tmp_path / "hang.ssp",
              stop_time=0.005)
    path = tmp_path / "hang.yaml"
    path.write_text(yaml.safe_dump({
        "name": "hang", "kind": "sweep", "system": "hang.ssp", "step": {"input": "h.u"},
        "observe": {"response": "h.y"}, "simulation": {"stop_time": 0.005, "step": 0.001},
        "parameters": {"zip": {"h.hang": hang, "step.target": list(range(1, len(hang) + 1))}},
        "metrics": ["final_error"], "expressions": {"y_final": "final(h.y)"}}))
    return path


def _sweep(path: Path, out: Path, *options) -> tuple[int, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PHD_COSIM_END_SECONDS": "1"}
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", path, "--out", out, "--quiet", *options],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        _, err = process.communicate(timeout=240)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.communicate()
    return process.returncode, err


@pytest.mark.slow
def test_a_serial_sweep_keeps_every_row_when_an_fmu_end_hangs(tmp_path):
    path = _sweep_file(tmp_path, [0.0, 1.0, 0.0, 0.0])
    code, err = _sweep(path, tmp_path / "out", "--serial")
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1, err
    assert "'h' did not return from fmi2Terminate within 1 s" in lines[0] and "results are kept" in lines[0]
    table = read_results(tmp_path / "out")
    assert table["status"].tolist() == ["ok"] * 4
    assert table["y_final"].tolist() == [1.0, 2.0, 3.0, 4.0]


@pytest.mark.slow
def test_a_serial_sweep_without_the_hang_exits_0(tmp_path):
    code, err = _sweep(_sweep_file(tmp_path, [0.0, 0.0, 0.0]), tmp_path / "out", "--serial")
    assert code == 0, err
    assert read_results(tmp_path / "out")["y_final"].tolist() == [1.0, 2.0, 3.0]


@pytest.mark.slow
def test_a_dask_sweep_keeps_every_row_when_an_fmu_end_hangs(tmp_path):
    code, err = _sweep(_sweep_file(tmp_path, [0.0, 1.0, 0.0, 1.0, 0.0]), tmp_path / "out", "--workers", "2")
    assert code == 0, err
    table = read_results(tmp_path / "out")
    assert table["status"].tolist() == ["ok"] * 5
    assert table["y_final"].tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]
