"""jacobi-exchange-after-step equals ecos (ecospy) bit for bit once an FMU has direct feedthrough: on the chain
source -> gain -> gain (tests/support/chain.py) every recorded output and input, and on controller -> gain FMU ->
ArmPlant (the controller's first torque is computed on leaving initialization) the angle and the torque. OSP
libcosim (libcosimpy) feeds the FMUs the same values (the loop's angle and torque are equal bit for bit) but
records a feedthrough output before the exchange (its closed form on the chain below). The step 2**-9 s is exact
in binary and in libcosim's nanoseconds, so that the three hosts pass the same t and h to every doStep (with 1 ms, ecos accumulates t and libcosim computes h as a difference of
times, which moves the plant's angle by ~1e-15 rad). Must-fail: jacobi-exchange-before-step (alias jacobi) differs
from ecos by its closed form on the chain and by more than 1e-3 rad on the loop."""
import numpy as np
import pytest

from cosim.master.execution import SimulationConfig, simulate
from cosim.master.system import Component, Connection, System
from tests.support.chain import H, K1, K2, LINKS, VALUES, chain_fmus, chain_source, chain_system, x
from tests.support.other_hosts import ecos_run, libcosim_run

pytestmark = pytest.mark.hosts
N = 8
CHAIN_VARIABLES = ("g1.y", "g2.y", "g1.u", "g2.u")


@pytest.fixture(scope="module")
def chain(tmp_path_factory, gain_fmu):
    source = chain_source(tmp_path_factory.mktemp("chain"))
    fmus = chain_fmus(source, gain_fmu)
    other = {v: (ecos_run(v, N, H, fmus=fmus, connections=LINKS, values=VALUES),
                 libcosim_run(v, N, H, fmus=fmus, connections=LINKS, values=VALUES)) for v in CHAIN_VARIABLES}
    return chain_system(source, gain_fmu), other


def master(system, algorithm, steps, h, loop="auto"):
    return simulate(system, SimulationConfig(stop_time=steps * h, step=h, algorithm=algorithm, loop=loop,
                                             progress=False))


@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_the_chain_equals_ecos(chain, loop):
    system, other = chain
    r = master(system, "jacobi-exchange-after-step", N, H, loop)
    for v in CHAIN_VARIABLES:
        assert np.array_equal(r[v], other[v][0]), v


def test_libcosim_feeds_the_chain_as_ecos_and_shows_its_outputs_before_the_exchange(chain):
    """libcosim sets the exchanged inputs at its next doStep and reads outputs right after doStep, so its record
    (from t = h) of a feedthrough output is the value before the exchange: y1[n] = k1*x[n-1],
    y2[n] = k1*k2*x[max(n-2, 0)], the master's jacobi-exchange-after-step record one row late (and
    jacobi-exchange-before-step's); the values the gains step with are ecos's."""
    system, other = chain
    n = np.arange(1, N + 1)
    assert np.array_equal(other["g1.y"][1], K1 * x(n - 1))
    assert np.array_equal(other["g2.y"][1], K1 * K2 * x(np.maximum(n - 2, 0)))
    after = master(system, "jacobi-exchange-after-step", N, H)
    for v in ("g1.y", "g2.y"):
        assert np.array_equal(other[v][1], after[v][:-1]), v


def test_jacobi_exchange_before_step_differs_from_ecos_by_its_closed_form(chain):
    system, other = chain
    n = np.arange(N + 1)
    for algorithm in ("jacobi-exchange-before-step", "jacobi"):
        difference = master(system, algorithm, N, H)["g1.y"] - other["g1.y"][0]
        assert np.array_equal(difference, K1 * (x(np.maximum(n - 1, 0)) - x(n)))  # -k1*(2n - 1)*h**2, n >= 1
        assert np.all(difference[1:] < 0)


LOOP_H, LOOP_STEPS = 2.0 ** -9, 1000  # 1.95 s
CTRL = {"q_des": 1.0, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0}
LOOP_VALUES = {"ctrl": CTRL, "gain": {"k": 1.5}, "plant": {"J": 0.187 * 1.5}}
LOOP_LINKS = [("plant.q_meas", "ctrl.q"), ("plant.qd_meas", "ctrl.qd"), ("ctrl.tau", "gain.u"),
              ("gain.y", "plant.tau_cmd")]


@pytest.fixture(scope="module")
def loop(controller_fmu, gain_fmu, plant_fmu):
    fmus = {"ctrl": controller_fmu, "gain": gain_fmu, "plant": plant_fmu}
    system = System(components=tuple(Component(name, f.path, LOOP_VALUES[name]) for name, f in fmus.items()),
                    connections=tuple(Connection(a, b) for a, b in LOOP_LINKS), record=("plant.q", "ctrl.tau"))
    other = {v: (ecos_run(v, LOOP_STEPS, LOOP_H, fmus=fmus, connections=LOOP_LINKS, values=LOOP_VALUES),
                 libcosim_run(v, LOOP_STEPS, LOOP_H, fmus=fmus, connections=LOOP_LINKS, values=LOOP_VALUES))
             for v in ("plant.q", "ctrl.tau")}
    return system, other


def test_controller_gain_plant_equals_ecos_and_libcosim(loop):
    system, other = loop
    r = master(system, "jacobi-exchange-after-step", LOOP_STEPS, LOOP_H)
    assert r["plant.q"].max() > 1.1  # overshoots: a non-trivial comparison
    for v in ("plant.q", "ctrl.tau"):
        ecos, libcosim = other[v]
        assert np.array_equal(r[v], ecos), (v, np.max(np.abs(r[v] - ecos)))
        assert np.array_equal(r[v][1:], libcosim), (v, np.max(np.abs(r[v][1:] - libcosim)))


def test_controller_gain_plant_differs_from_ecos_in_the_other_algorithms(loop):
    """jacobi-exchange-before-step propagates the first torque through the gain before the first step (ecos: one
    step later), so its whole response runs one step ahead; Gauss-Seidel has no lag at all."""
    system, other = loop
    for algorithm in ("jacobi-exchange-before-step", "gauss-seidel"):
        assert np.max(np.abs(master(system, algorithm, LOOP_STEPS, LOOP_H)["plant.q"] - other["plant.q"][0])) > 1e-3
