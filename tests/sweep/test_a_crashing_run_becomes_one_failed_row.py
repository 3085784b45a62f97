"""A run that kills its worker process (a third-party FMU built here with plain `pythonfmu build`, no guards, that
calls os._exit in fmi2DoStep for one parameter value): its task dies on every retry, is split into single runs,
and that one run becomes a failed row while every other run of the sweep completes."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import load_scenario
from cosim.formats.ssp import write_ssp
from cosim.sweep.engine import run_sweep
from cosim.sweep.store import read_results
from cosim.master.system import Component, System

CRASHER = '''
import os
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Crasher(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.crash = 0.0, 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("crash", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    getter=lambda: self.u))

    def do_step(self, current_time, step_size):
        if self.crash == 1.0:
            os._exit(3)
        return True
'''


@pytest.mark.slow
def test_a_run_that_kills_its_worker_becomes_one_failed_row(tmp_path):
    (tmp_path / "crasher.py").write_text(CRASHER)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(tmp_path / "crasher.py"), "-d",
                    str(tmp_path)], check=True, capture_output=True)
    write_ssp(System(components=(Component("c", tmp_path / "Crasher.fmu", {}),)), tmp_path / "crash.ssp",
              stop_time=0.005)
    path = tmp_path / "crash.yaml"
    path.write_text(yaml.safe_dump({
        "name": "crash", "kind": "sweep", "system": "crash.ssp", "step": {"input": "c.u"},
        "observe": {"response": "c.y"}, "simulation": {"stop_time": 0.005, "step": 0.001}, "batch_size": 3,
        "parameters": {"zip": {"c.crash": [0.0, 0.0, 0.0, 0.0, 1.0, 0.0], "step.target": [1, 2, 3, 4, 5, 6]}},
        "metrics": ["final_error"], "expressions": {"y_final": "final(c.y)"}, "retries": 1}))
    import dask
    import distributed  # noqa: F401 - its defaults must be in dask's config before it is changed and restored

    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):  # KilledWorker after 2 deaths
        summary = run_sweep(load_scenario(path), tmp_path / "out", workers=2, progress=False)
    table = read_results(tmp_path / "out")
    assert summary["failed"] == 1
    assert table["status"].tolist() == ["ok"] * 4 + ["failed", "ok"]
    assert "KilledWorker" in table["error"][4] or "died" in table["error"][4], table["error"][4]
    assert table["y_final"][[0, 1, 2, 3, 5]].tolist() == [1.0, 2.0, 3.0, 4.0, 6.0]
    assert np.isnan(table["y_final"][4])
