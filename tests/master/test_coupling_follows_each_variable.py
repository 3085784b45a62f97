"""Coupling semantics per variable: undeclared dependencies (plain pythonfmu FMUs) are initialized by fixed-point
iteration, Jacobi reads every output before setting any input, component cycles without a variable cycle run
exactly, and Integer and Boolean outputs connect to inputs of their own type."""
import itertools
import warnings

import numpy as np
import pytest

from cosim.analysis.matching import match_pd
from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.errors import ConfigurationError
from cosim.master.system import Component, Connection, System
from tests.support.plain_fmus import build_plain_fmu
from cosim.fmus.plant_build import ARM_PLANT

PLAIN_ARM = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from arm_dynamics import DelayLine, PlantParams, integrate


class PlainArm(Fmi2Slave):
    """The ArmPlant's equations with an ideal encoder, as a user would package them: no dependencies declared."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau_cmd = self.tau_dist = 0.0
        self.J = 0.187
        self.q = self.qd = self.q_meas = self.qd_meas = self.tau_act = 0.0
        for name in ("tau_cmd", "tau_dist"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        for name in ("q", "qd", "q_meas", "qd_meas", "tau_act"):
            self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Real("J", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def exit_initialization_mode(self):
        self.p = PlantParams(J=self.J).check()
        self.x = (self.p.q0, self.p.qd0, 0.0, 0.0)
        self.delay = DelayLine(self.p.sea_delay)
        self.publish()

    def do_step(self, current_time, step_size):
        self.delay.push(current_time, self.tau_cmd)
        x = self.x
        for duration, u_d in self.delay.pieces(current_time, current_time + step_size):
            x = integrate(self.p, x, u_d, self.tau_dist, duration)
        self.x = x
        self.publish()
        return True

    def publish(self):
        self.q, self.qd, self.tau_act, _ = self.x
        self.q_meas, self.qd_meas = self.q, self.qd
'''

FEEDTHROUGH = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {cls}(Fmi2Slave):
    """y = u at once (direct feedthrough, undeclared)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    getter=lambda: self.u))

    def do_step(self, current_time, step_size):
        return True
'''

COUNTER = '''
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class {cls}(Fmi2Slave):
    """After n steps: x = n (Real), count = n (Integer), odd = n is odd (Boolean); no inputs."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x, self.count, self.odd = 0.0, 0, False
        self.register_variable(Real("x", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Integer("count", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("odd", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))

    def do_step(self, current_time, step_size):
        self.count += 1
        self.x, self.odd = float(self.count), self.count % 2 == 1
        return True
'''

ECHO = '''
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer


class EchoDiscrete(Fmi2Slave):
    """n_out = 10 * n_in and b_out = not b_in, at once."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n_in, self.b_in = 0, False
        self.register_variable(Integer("n_in", causality=Fmi2Causality.input, variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("b_in", causality=Fmi2Causality.input, variability=Fmi2Variability.discrete))
        self.register_variable(Integer("n_out", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
                                       getter=lambda: 10 * self.n_in))
        self.register_variable(Boolean("b_out", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete,
                                       getter=lambda: not self.b_in))

    def do_step(self, current_time, step_size):
        return True
'''

# A and B each have one output that follows an input at once and one that is a state; the dependencies are
# declared (to_xml), so A.cont_out -> B.cont_in and B.disc_out -> A.disc_in close a cycle of components only.
CROSSED = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {cls}(Fmi2Slave):
    """state = number of steps * {scale}; {follower} = {gain} * {driven} at once (declared)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.{driven} = 0.0
        self.{state} = 0.0
        self.register_variable(Real("{driven}", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("{state}", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous))
        self.register_variable(Real("{follower}", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous, getter=lambda: {gain} * self.{driven}))

    def do_step(self, current_time, step_size):
        self.{state} += {scale}
        return True

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {{}})
        outputs = root.find("ModelStructure/Outputs")
        for unknown in outputs:
            unknown.set("dependencies", "1" if unknown.get("index") == "3" else "")
            unknown.set("dependenciesKind", "fixed" if unknown.get("index") == "3" else "")
        return root
'''


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plain")
    fmus = {"arm": build_plain_fmu(folder, "plain_arm_undeclared", PLAIN_ARM, ARM_PLANT / "arm_dynamics.py"),
            "counter": build_plain_fmu(folder, "plain_counter", COUNTER.format(cls="Counter")),
            "echo": build_plain_fmu(folder, "plain_echo_discrete", ECHO)}
    fmus["ft"] = build_plain_fmu(folder, "plain_feedthrough", FEEDTHROUGH.format(cls="Feedthrough"))
    fmus["A"] = build_plain_fmu(folder, "plain_crossed_a", CROSSED.format(
        cls="CrossedA", driven="disc_in", state="cont_out", follower="a_y", gain=2.0, scale=1.0))
    fmus["B"] = build_plain_fmu(folder, "plain_crossed_b", CROSSED.format(
        cls="CrossedB", driven="cont_in", state="disc_out", follower="b_y", gain=3.0, scale=10.0))
    return fmus


def test_a_plant_without_declared_dependencies_runs_the_loop_exactly_like_the_declared_one(plain, controller_fmu,
                                                                                           plant_fmu):
    """T.1's PHD gains on a 50 kg.m2 arm, 2 s, Gauss-Seidel: the plain pythonfmu plant (every output depends on
    every input, a possible loop in initialization) gives the declared plant's trajectory."""
    m = match_pd(1000.0, 89.44, 50.0)
    ctrl = {"law": 1, "k": m.k_phd, "beta": m.beta, "q_des": 1.0}
    config = SimulationConfig(stop_time=2.0, step=1e-3, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the controller has no direct feedthrough: no loop while stepping
        undeclared = simulate(standard_closed_loop(controller_fmu.path, plain["arm"], ctrl, {"J": 50.0}), config)
    declared = simulate(standard_closed_loop(controller_fmu.path, plant_fmu.path, ctrl, {"J": 50.0}), config)
    assert declared["plant.q"].max() > 1.4  # T.1 overshoots about 53 %: the loop really ran
    for name in declared.dtype.names:
        assert np.allclose(undeclared[name], declared[name], rtol=0, atol=1e-12), name


def chain_system(fmus, order, n=6):
    """src.x -> f1.u, f1.y -> f2.u, ..., each f a direct feedthrough, declared in `order`."""
    components = {"src": Component("src", fmus["counter"])}
    components.update({f"f{k}": Component(f"f{k}", fmus["ft"]) for k in range(1, n + 1)})
    connections = [Connection("src.x", "f1.u")] + [Connection(f"f{k}.y", f"f{k + 1}.u") for k in range(1, n)]
    return System(components=tuple(components[name] for name in order), connections=tuple(connections),
                  record=tuple(f"f{k}.y" for k in range(1, n + 1)))


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_chain_of_feedthroughs_gives_the_same_result_in_every_declaration_order(plain, algorithm):
    """Jacobi: f_k.y(t_n) = max(0, n - k) (one step of lag per hop: every output is read at t_n before any input
    is set); Gauss-Seidel: f_k.y(t_n) = n. The same in order, reversed and shuffled."""
    names = ["src"] + [f"f{k}" for k in range(1, 7)]
    orders = [names, names[::-1], ["f3", "f5", "src", "f1", "f6", "f2", "f4"]]
    n = np.arange(21)
    for order in orders:
        r = simulate(chain_system(plain, order), SimulationConfig(stop_time=0.2, step=0.01, algorithm=algorithm))
        for k in range(1, 7):
            expected = np.maximum(0, n - k) if algorithm == "jacobi" else n
            assert np.array_equal(r[f"f{k}.y"], expected), (order, k, r[f"f{k}.y"][:10])


def test_a_cycle_of_components_without_a_cycle_of_variables_runs_exactly(plain):
    """A.cont_out -> B.cont_in and B.disc_out -> A.disc_in: A.a_y = 2*A.disc_in and B.b_y = 3*B.cont_in follow at
    once, but no variable depends on itself. No warning; at every communication point a_y = 2*disc_out and
    b_y = 3*cont_out of the same point."""
    system = System(components=(Component("A", plain["A"]), Component("B", plain["B"])),
                    connections=(Connection("A.cont_out", "B.cont_in"), Connection("B.disc_out", "A.disc_in")),
                    record=("A.cont_out", "A.a_y", "B.disc_out", "B.b_y"))
    for algorithm in ("gauss-seidel", "jacobi"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            r = simulate(system, SimulationConfig(stop_time=0.1, step=0.01, algorithm=algorithm))
        n = np.arange(11)
        assert np.array_equal(r["A.cont_out"], n) and np.array_equal(r["B.disc_out"], 10 * n)
        if algorithm == "gauss-seidel":
            assert np.array_equal(r["A.a_y"], 20 * n) and np.array_equal(r["B.b_y"], 3 * n)
        else:  # each input holds the other's output of the previous point
            assert np.array_equal(r["A.a_y"], 20 * np.maximum(n - 1, 0))
            assert np.array_equal(r["B.b_y"], 3 * np.maximum(n - 1, 0))


def test_integer_and_boolean_connections_carry_their_values(plain):
    system = System(components=(Component("echo", plain["echo"]), Component("src", plain["counter"])),
                    connections=(Connection("src.count", "echo.n_in"), Connection("src.odd", "echo.b_in")),
                    record=("src.count", "echo.n_out", "echo.b_out"))
    r = simulate(system, SimulationConfig(stop_time=0.1, step=0.01))
    n = np.arange(11)
    assert np.array_equal(r["src.count"], n) and np.array_equal(r["echo.n_out"], 10 * n)
    assert np.array_equal(r["echo.b_out"], (n % 2 == 0).astype(float))


@pytest.mark.parametrize("connection, message", [
    (Connection("src.count", "echo.n_in", gain=2.0), "allows only gain 1, offset 0"),
    (Connection("src.count", "echo.b_in"), "an Integer output can only feed an input of the same type, not Boolean"),
    (Connection("src.x", "echo.n_in"), "a Real output can only feed an input of the same type, not Integer"),
])
def test_a_discrete_connection_of_another_type_or_with_a_gain_is_refused(plain, connection, message):
    system = System(components=(Component("echo", plain["echo"]), Component("src", plain["counter"])),
                    connections=(connection,))
    with pytest.raises(ConfigurationError, match=message):
        simulate(system, SimulationConfig(stop_time=0.1, step=0.01))
