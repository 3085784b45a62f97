"""An FMU that asks to terminate (fmi2Discard with fmi2Terminated, like the Reference-FMUs' Stair at its end)
ends the run cleanly: the rows so far and, as fmpy records it, a last row with the values read after the request
labelled with the time the FMU reports (fmi2LastSuccessfulTime) are the result, the event is recorded with that
time, the CLI exits 0 with a note or 1 with --strict. Checked against fmpy.simulate_fmu."""
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.master.execution import SimulationConfig, simulate
from cosim.formats.results import read_csv
from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, Connection, System
from tests.support.plain_fmus import build_plain_fmu

STOPPING = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class StoppingSource(Fmi2Slave):
    """x = number of steps; do_step returns False (asks to end) from t = 0.1 s."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        if current_time >= 0.1 - 1e-9:
            return False
        self.x += 1.0
        return True
'''


def test_a_stair_that_ends_at_9_s_gives_fmpys_rows_and_its_end_time(stair_fmu):
    """stop_time = 9 s, step 0.2 s, run to 10 s: the step from 8.8 s asks to terminate at 9.0 s."""
    system = System(components=(Component("stair", stair_fmu.path, {"stop_time": 9.0}),), record=("stair.counter",))
    r = simulate(system, SimulationConfig(stop_time=10.0, step=0.2))
    reference = simulate_fmu(str(stair_fmu.path), stop_time=10.0, step_size=0.2, output_interval=0.2,
                             start_values={"stop_time": 9.0}, output=["counter"])
    assert reference["time"][-1] == 9.0  # fmpy ends there, recording the FMU's last successful time
    # fmpy accumulates t += h, the master computes n*h: the same grid to the last bits
    assert np.allclose(r["time"], reference["time"], rtol=0, atol=1e-12) and r["time"][-1] == 9.0
    assert np.array_equal(r["stair.counter"], reference["counter"])
    assert np.array_equal(r["stair.counter"], np.arange(46))  # the step to 9 s counts: 45 at 9.0 s, 44 at 8.8 s
    (event,) = r.events
    assert event["event"] == "terminated" and event["component"] == "stair"
    assert event["time"] == 9.0 and event["step_start"] == pytest.approx(8.8)
    assert "reached stop_time 9 s" in event["message"]


def test_a_terminating_component_ends_a_coupled_run_without_retries(stair_fmu):
    system = System(components=(Component("a", stair_fmu.path, {"stop_time": 0.05}), Component("b", stair_fmu.path)),
                    connections=(Connection("a.y", "b.u"),), record=("a.counter", "b.counter"))
    r = simulate(system, SimulationConfig(stop_time=0.1, step=0.01, discard_retries=3))
    # a stops the run in the step from 0.04 s: the last row at 0.05 s has its count after that step (5) and b's
    # before it (b steps after a: 4)
    assert list(r["time"]) == [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]
    assert np.array_equal(r["a.counter"], np.arange(6)) and [e["event"] for e in r.events] == ["terminated"]
    assert np.array_equal(r["b.counter"], [0, 1, 2, 3, 4, 4])
    assert r.events[0]["time"] == 0.05


def test_a_plain_pythonfmu_that_returns_false_ends_the_run_with_a_note_or_fails_with_strict(tmp_path):
    fmu = build_plain_fmu(tmp_path / "fmu", "plain_stopping_source", STOPPING)
    system = System(components=(Component("src", fmu),), record=("src.x",))
    r = simulate(system, SimulationConfig(stop_time=1.0, step=0.01))
    assert np.array_equal(r["src.x"], np.arange(11)) and r.events[0]["event"] == "terminated"
    ssp = write_ssp(system, tmp_path / "stop.ssp", stop_time=1.0)
    for strict, code in ((False, 0), (True, 1)):
        out = tmp_path / f"r{int(strict)}.csv"
        run = subprocess.run([sys.executable, "-m", "cosim.cli", "simulate", str(ssp), "--step", "0.01", "--out",
                              str(out), "--quiet"] + (["--strict"] if strict else []),
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == code, run.stderr
        word = "error" if strict else "note"
        assert f"phd-cosim simulate: {word}: src asked to terminate the simulation at t = " in run.stderr, run.stderr
        assert len(read_csv(out)) == 11
