"""A signal carried into an SSP by SignalSource.fmu has its value at t0 already in Initialization Mode, as the
master's own signals have: an input read there (a clocked input, held by the master from Initialization Mode to the
clock's first tick; or a controller's input its first torque depends on) gets f(t0), not SignalSource's 0.0. So the
SSP gives the system file's rows bit for bit (README: "Its SSP gives the same result") for the FMI 2.0, plain FMI 3.0
and clocked FMI 3.0 controllers, under every algorithm, for constant, step, ramp, sine and chirp signals whose value at t0 is not the
input's start value (0), at t0 = 0 and at t0 != 0. A table, which SignalSource.fmu cannot carry, stays in the signals
file beside the SSP and gives the same rows too.

Found as ctrl.tau(0) = 0.0 from the SSP against 30.0 from the system file (clocked controller, a unit step at t = 0
on its clocked input q_des)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from cosim.fmus.build import build_signal_source
from cosim.fmus.signal_sources import with_signal_sources
from cosim.formats.ssp import read_ssp, write_ssp
from cosim.master.algorithms import ALGORITHMS
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import Chirp, Constant, Ramp, Sine, Step, Table
from cosim.master.system import Component, Connection, System
from tests.support.fmi3_fixtures import controller_clocked_fmu, controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401

pytestmark = [pytest.mark.gcc, pytest.mark.timeout(300)]

K = 30.0  # PD gain [N.m/rad]: with q(t0) = qd(t0) = 0 and qd_des = 0, tau(t0) = K * q_des(t0)
CTRL = {"law": 2, "k": K, "b": 1.83}
# (signal, its value at t0 [rad], t0 [s]): each at t0 differs from q_des's start value 0
SIGNALS = {
    "constant": (Constant(0.6), 0.6, 0.0),
    "step": (Step(0.0, 1.0), 1.0, 0.0),
    "step-late-t0": (Step(0.25, 1.0), 1.0, 0.5),
    "ramp": (Ramp(2.0, 0.0, 0.5), 0.5, 0.0),
    "ramp-late-t0": (Ramp(2.0, 0.0, 0.5), 0.5 + 2.0 * 0.5, 0.5),
    "sine": (Sine(0.7, 3.0, math.pi / 2), 0.7 * math.sin(math.pi / 2), 0.0),
    "sine-late-t0": (Sine(0.7, 3.0, 0.0, 0.1), 0.1 + 0.7 * math.sin(3.0 * 0.5), 0.5),
    "chirp-late-t0": (Chirp(0.9, 2.0, 6.0, 1.0), 0.9 * math.sin(2.0 * 0.5 + 0.5 * 4.0 / 1.0 * 0.5 * 0.5), 0.5),
}
KINDS = ("fmi2", "fmi3", "clocked")
ALGORITHM_NAMES = sorted(set(ALGORITHMS) - {"jacobi"})  # 'jacobi' is jacobi-exchange-before-step's alias


@pytest.fixture(scope="module")
def signal_source(tmp_path_factory):
    return build_signal_source(tmp_path_factory.mktemp("source"))


@pytest.fixture
def fmus(request, kind, controller_fmu, plant_fmu):
    if kind == "fmi2":
        return controller_fmu.path, plant_fmu.path
    plant = request.getfixturevalue("plant_fmi3_fmu").path
    controller = request.getfixturevalue("controller_clocked_fmu" if kind == "clocked" else "controller_fmi3_fmu")
    return controller.path, plant


def loop(fmus, signal) -> System:
    controller, plant = fmus
    return System(components=(Component("ctrl", controller, CTRL), Component("plant", plant, {"J": 0.187})),
                  connections=(Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
                               Connection("ctrl.tau", "plant.tau_cmd")),
                  signals={"ctrl.q_des": signal}, record=("plant.q", "plant.qd", "ctrl.tau"))


def through_ssp(system: System, signal_source, folder) -> System:
    """The system as `phd-cosim ssp` writes it (each signal a SignalSource instance) and `simulate X.ssp` reads it."""
    path = write_ssp(with_signal_sources(system, signal_source), folder / "loop.ssp")
    back = read_ssp(path, folder / "fmus")
    return System(back.components, back.connections, record=system.record)


def run(system: System, t0: float, algorithm: str):
    return simulate(system, SimulationConfig(stop_time=t0 + 0.01, start_time=t0, step=0.001, algorithm=algorithm))


@pytest.mark.parametrize("algorithm", ALGORITHM_NAMES)
@pytest.mark.parametrize("name", list(SIGNALS))
@pytest.mark.parametrize("kind", KINDS)
def test_the_ssp_gives_the_system_files_rows_bit_for_bit(tmp_path, signal_source, fmus, kind, name, algorithm):
    signal, at_t0, t0 = SIGNALS[name]
    assert signal(t0) == at_t0 != 0.0  # the closed form, and not the input's start value
    system = loop(fmus, signal)
    direct, ssp = run(system, t0, algorithm), run(through_ssp(system, signal_source, tmp_path), t0, algorithm)
    assert ssp["ctrl.tau"][0] == pytest.approx(K * at_t0, rel=1e-15), (ssp["ctrl.tau"][:3], K * at_t0)
    assert direct["ctrl.tau"][0] == pytest.approx(K * at_t0, rel=1e-15)
    assert direct.dtype.names == ssp.dtype.names
    for column in direct.dtype.names:
        assert np.array_equal(direct[column], ssp[column]), (column, direct[column][:3], ssp[column][:3])
    assert np.ptp(direct["plant.q"]) > 0  # the arm moved: the rows compared are not all zeros


@pytest.mark.parametrize("kind", KINDS)
def test_a_table_beside_the_ssp_gives_the_system_files_rows(tmp_path, fmus, kind):
    """A table stays in the signals file beside the SSP: the SSP's system with those signals runs the same rows."""
    table = Table((0.0, 0.005, 0.01), (0.8, -0.2, 0.3))
    system = loop(fmus, table)
    path = write_ssp(System(system.components, system.connections), tmp_path / "loop.ssp")
    back = read_ssp(path, tmp_path / "fmus")
    beside = System(back.components, back.connections, signals=system.signals, record=system.record)
    for algorithm in ALGORITHM_NAMES:
        direct, ssp = run(system, 0.0, algorithm), run(beside, 0.0, algorithm)
        assert direct["ctrl.tau"][0] == pytest.approx(K * 0.8, rel=1e-15)
        for column in direct.dtype.names:
            assert np.array_equal(direct[column], ssp[column]), (algorithm, column)


@pytest.mark.parametrize("t0", [0.0, 0.5])
def test_fmpy_reads_the_signal_at_t0_in_initialization_mode(tmp_path, signal_source, t0):
    """fmpy, an independent host: y is f(t0) after fmi2EnterInitializationMode (a ramp with slope 2, offset 0.5),
    before it is left; and still after it is left (the value the master's signals give at t0)."""
    description = read_model_description(str(signal_source))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(signal_source), str(tmp_path / "x")),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="source")
    slave.instantiate()
    try:
        slave.setInteger([vr["kind"]], [3])
        slave.setReal([vr["slope"], vr["offset"]], [2.0, 0.5])
        slave.setupExperiment(startTime=t0)
        slave.enterInitializationMode()
        in_initialization = slave.getReal([vr["y"]])[0]
        slave.setReal([vr["offset"]], [0.25])  # a parameter set in Initialization Mode counts too
        changed = slave.getReal([vr["y"]])[0]
        slave.exitInitializationMode()
        after = slave.getReal([vr["y"]])[0]
        slave.terminate()
    finally:
        slave.freeInstance()
    assert in_initialization == 0.5 + 2.0 * t0
    assert changed == after == 0.25 + 2.0 * t0


@pytest.mark.hosts
@pytest.mark.parametrize("host", ["ecos", "libcosim"])
@pytest.mark.parametrize("name", ["step", "ramp"])
def test_ecos_and_libcosim_see_the_signal_at_t0_as_the_master_does(signal_source, controller_fmu, plant_fmu, host,
                                                                   name):
    """ecos and libcosim (independent hosts) run the signal as SignalSource.fmu and give the rows of the master's
    jacobi-exchange-after-step on the system file: tau(t0) = K * f(t0) (with SignalSource's old 0.0 in
    Initialization Mode they gave tau(0) = 0 and the arm one step late, 3e-4 rad at 10 ms)."""
    from cosim.checks.hosts import run_in_host

    signal, at_t0, _ = SIGNALS[name]
    system = loop((controller_fmu.path, plant_fmu.path), signal)
    names = ["plant.q", "ctrl.tau"]
    _, master = run_in_host("master", system, 0.01, 0.001, names, algorithm="jacobi-exchange-after-step")
    times, theirs = run_in_host(host, system, 0.01, 0.001, names, signal_source=signal_source)
    skip = len(master["plant.q"]) - len(times)  # libcosim's record starts at t = step
    if host == "ecos":
        assert theirs["ctrl.tau"][0] == K * at_t0
    for column in names:
        assert np.allclose(theirs[column], master[column][skip:], rtol=0, atol=1e-15), (column, theirs[column][:3])
    assert np.ptp(master["plant.q"]) > 1e-4
