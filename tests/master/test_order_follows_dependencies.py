"""Gauss-Seidel steps components in the order their direct feedthrough requires; algebraic loops are reported
with the variables on the cycle."""
import numpy as np
import pytest

from cosim.master.execution import SimulationConfig, simulate
from cosim.errors import ConfigurationError, SimulationError
from cosim.master.system import Component, Connection, System
from tests.support.fmus.signal_source_fmu import signals

H = 0.01


def chain(gain_fmu, signal_source_fmu):
    """Declared gain first, source second: the order must come from the dependencies, not the declaration."""
    return System(components=(Component("gain", gain_fmu.path, {"k": 3.0}), Component("src", signal_source_fmu.path)),
                  connections=(Connection("src.q", "gain.u"),), record=("gain.y",))


def test_gauss_seidel_runs_the_source_before_the_feedthrough_gain(gain_fmu, signal_source_fmu):
    r = simulate(chain(gain_fmu, signal_source_fmu), SimulationConfig(stop_time=0.5, step=H))
    assert np.allclose(r["gain.y"], [3.0 * signals(t)[2] for t in r["time"]], rtol=0, atol=1e-15)


def test_jacobi_lags_the_feedthrough_by_one_step(gain_fmu, signal_source_fmu):
    r = simulate(chain(gain_fmu, signal_source_fmu), SimulationConfig(stop_time=0.5, step=H, algorithm="jacobi"))
    assert np.allclose(r["gain.y"][1:], [3.0 * signals(t)[2] for t in r["time"][:-1]], rtol=0, atol=1e-15)


def test_algebraic_loop_is_broken_at_a_named_connection_with_a_warning(gain_fmu):
    """a.y = 0.5*a.u, b.y = 0.5*b.u + ..., fed in a ring with an offset: Gauss-Seidel steps a first, so a.u takes
    b.y of the previous communication point: y_a[n+1] = 0.5*(y_b[n] + 1), y_b[n+1] = 0.5*y_a[n+1]."""
    from cosim.master.coupling import AlgebraicLoopWarning

    system = System(components=(Component("a", gain_fmu.path, {"k": 0.5}), Component("b", gain_fmu.path, {"k": 0.5})),
                    connections=(Connection("a.y", "b.u"), Connection("b.y", "a.u", offset=1.0)),
                    record=("a.y", "b.y"))
    with pytest.warns(AlgebraicLoopWarning, match="algebraic loop") as caught:
        r = simulate(system, SimulationConfig(stop_time=0.1, step=H))
    message = str(caught[0].message)
    assert "a.u" in message and "b.y" in message and "breaks it at b.y -> a.u" in message, message
    ya, yb = [], []
    a = b = 0.0
    # initialization: the fixed point of a = 0.5*(b + 1), b = 0.5*a is a = 2/3, b = 1/3
    a, b = 2.0 / 3.0, 1.0 / 3.0
    ya.append(a), yb.append(b)
    for _ in range(10):
        a = 0.5 * (b + 1.0)
        b = 0.5 * a
        ya.append(a), yb.append(b)
    assert np.allclose(r["a.y"], ya, rtol=0, atol=1e-12) and np.allclose(r["b.y"], yb, rtol=0, atol=1e-12)


@pytest.mark.parametrize("algorithm", ["jacobi-exchange-after-step", "jacobi-exchange-before-step"])
def test_under_jacobi_the_loop_warning_names_the_algorithm_not_gauss_seidel(gain_fmu, algorithm):
    """Under a Jacobi algorithm every input lags one communication step: the warning says so, naming the algorithm
    that runs (not Gauss-Seidel and a cut connection)."""
    from cosim.master.coupling import AlgebraicLoopWarning

    system = System(components=(Component("a", gain_fmu.path, {"k": 0.5}), Component("b", gain_fmu.path, {"k": 0.5})),
                    connections=(Connection("a.y", "b.u"), Connection("b.y", "a.u", offset=1.0)))
    with pytest.warns(AlgebraicLoopWarning) as caught:
        simulate(system, SimulationConfig(stop_time=0.01, step=H, algorithm=algorithm))
    message = str(caught[0].message)
    assert f"{algorithm} does not solve it" in message and "Gauss-Seidel" not in message, message


def test_an_initial_loop_that_does_not_converge_is_one_line_naming_the_loop(gain_fmu):
    system = System(components=(Component("a", gain_fmu.path, {"k": 3.0}), Component("b", gain_fmu.path, {"k": 3.0})),
                    connections=(Connection("a.y", "b.u"), Connection("b.y", "a.u", offset=1.0)))
    with pytest.warns(UserWarning), pytest.raises(SimulationError, match="did not converge in 100 sweeps") as caught:
        simulate(system, SimulationConfig(stop_time=0.1, step=H))
    assert "a.y -> b.u, b.y -> a.u" in str(caught.value) and "\n" not in str(caught.value), str(caught.value)


def test_a_signal_on_a_feedthrough_input_reaches_its_output_at_once(gain_fmu):
    """gain.y = 3*u: with a signal on u, the recorded y after each step is 3 * the signal at that step's start,
    and a second gain fed by y sees it in the same macro step (Gauss-Seidel)."""
    from cosim.master.signals import Sine

    system = System(components=(Component("a", gain_fmu.path, {"k": 3.0}), Component("b", gain_fmu.path, {"k": 2.0})),
                    connections=(Connection("a.y", "b.u"),), record=("a.y", "b.y"),
                    signals={"a.u": Sine(amplitude=1.0, omega=5.0)})
    r = simulate(system, SimulationConfig(stop_time=0.5, step=H))
    expected = 3.0 * np.sin(5.0 * np.concatenate([[0.0], r["time"][:-1]]))
    assert np.allclose(r["a.y"], expected, rtol=0, atol=1e-15)
    assert np.allclose(r["b.y"], 2.0 * expected, rtol=0, atol=1e-15)
