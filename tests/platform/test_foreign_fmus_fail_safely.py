"""Third-party pythonfmu FMUs (plain `pythonfmu build`, no guard against pythonfmu 0.7.0's double release) that
raise are never called again: the process survives many such runs, the CLI exits 1 with the FMU's own message.
A NaN that first shows in the recorder is reported as such."""
import subprocess
import sys

import numpy as np
import pytest

from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.formats.results import read_csv
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, Connection, System
from tests.support.fmus.signal_source_fmu import signals
from tests.support.plain_fmus import build_plain_fmu

RAISING_PLANT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class RaisingPlant(Fmi2Slave):
    """q' = qd, qd' = tau_cmd (unit inertia, explicit Euler); do_step raises from t = 0.1 s."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau_cmd = self.tau_dist = 0.0
        self.q = self.qd = self.q_meas = self.qd_meas = 0.0
        for name in ("tau_cmd", "tau_dist"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        for name in ("q", "qd", "q_meas", "qd_meas"):
            self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        if current_time >= 0.1 - 1e-9:
            raise RuntimeError(f"plain plant gave up at t = {current_time:.3f} s")
        self.q, self.qd = self.q + step_size * self.qd, self.qd + step_size * self.tau_cmd
        self.q_meas, self.qd_meas = self.q, self.qd
        return True
'''


@pytest.fixture(scope="module")
def raising_plant(tmp_path_factory):
    return build_plain_fmu(tmp_path_factory.mktemp("raising"), "plain_raising_plant", RAISING_PLANT)


def gain_chain(gain_fmu, signal_source_fmu):
    return System(components=(Component("src", signal_source_fmu.path), Component("g", gain_fmu.path, {"k": 3.0})),
                  connections=(Connection("src.q", "g.u"),), record=("g.y",))


def test_a_plain_pythonfmu_plant_that_raises_is_never_called_again(raising_plant, controller_fmu, gain_fmu,
                                                                   signal_source_fmu):
    """20 runs through the API: each stops at t = 0.1 s with the plant's own message and its 101 rows; the raising
    instance is neither terminated nor freed; afterwards the process still simulates exactly."""
    system = standard_closed_loop(controller_fmu.path, raising_plant, {"law": 2, "k": 30.0, "b": 1.83, "q_des": 1.0},
                                  record=("plant.q", "ctrl.tau"))
    config = SimulationConfig(stop_time=0.5, step=1e-3, progress=False)
    for _ in range(20):
        with pytest.raises(PartialResultError) as caught:
            simulate(system, config)
        message = str(caught.value)
        assert message.startswith("plant: fmi2DoStep returned Fatal at t = 0.1 s"), message
        assert "plain plant gave up at t = 0.100 s" in message, message
        assert len(caught.value.result) == 101
        assert np.all(np.isfinite(caught.value.result["plant.q"]))
    from cosim.platform.pythonfmu_guards import ABANDONED

    assert len(ABANDONED) >= 20 and all(a is not None for a in ABANDONED)
    r = simulate(gain_chain(gain_fmu, signal_source_fmu), SimulationConfig(stop_time=0.5, step=0.01))
    assert np.allclose(r["g.y"], [3.0 * signals(t)[2] for t in r["time"]], rtol=0, atol=1e-15)


def test_the_cli_exits_1_with_the_plants_message_every_time(raising_plant, controller_fmu, tmp_path):
    ssp = write_ssp(standard_closed_loop(controller_fmu.path, raising_plant, {"law": 2, "k": 30.0, "b": 1.83,
                                                                                "q_des": 1.0}),
                    tmp_path / "raising.ssp", stop_time=0.5)
    for k in range(5):
        out = tmp_path / f"r{k}.csv"
        run = subprocess.run([sys.executable, "-m", "cosim.cli", "simulate", str(ssp), "--step", "0.001", "--out",
                              str(out), "--quiet"], capture_output=True, text=True, timeout=120)
        assert run.returncode == 1, (run.returncode, run.stderr)
        assert "plain plant gave up at t = 0.100 s" in run.stderr, run.stderr
        assert len(read_csv(out)) == 101


def test_a_nan_first_seen_by_the_recorder_names_the_variable_and_the_time(controller_fmu, plant_fmu, tmp_path):
    """q_des = 1e308: k*dq overflows, tau = inf + inf*0 = NaN at initialization; the message says so (it used to
    be a numpy dtype error about a half-written row)."""
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1e308})
    with pytest.raises(PartialResultError, match=r"^ctrl\.tau is NaN at t = 0\.0 s$") as caught:
        simulate(system, SimulationConfig(stop_time=0.1, step=1e-3))
    assert len(caught.value.result) == 0
    ssp = write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path), tmp_path / "loop.ssp", stop_time=0.1)
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "simulate", str(ssp), "--step", "0.001", "--set",
                          "ctrl.q_des=1e308", "--out", str(tmp_path / "r.csv"), "--quiet"], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 1 and run.stderr.strip() == "phd-cosim simulate: ctrl.tau is NaN at t = 0.0 s", \
        run.stderr
