"""Gauss-Seidel steps components in the order their direct feedthrough requires; algebraic loops are reported
with the variables on the cycle."""
import numpy as np
import pytest

from cosim.execution import SimulationConfig, simulate
from cosim.slave import ConfigurationError
from cosim.system import Component, Connection, System
from fmus.signal_source_fmu import signals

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


def test_algebraic_loop_is_reported_with_its_variables(gain_fmu):
    system = System(components=(Component("a", gain_fmu.path), Component("b", gain_fmu.path)),
                    connections=(Connection("a.y", "b.u"), Connection("b.y", "a.u")))
    with pytest.raises(ConfigurationError, match="algebraic loop") as caught:
        simulate(system, SimulationConfig(stop_time=0.1, step=H))
    assert "a.y -> b.u -> b.y" in str(caught.value) and "b.y -> a.u -> a.y" in str(caught.value), str(caught.value)


def test_a_signal_on_a_feedthrough_input_reaches_its_output_at_once(gain_fmu):
    """gain.y = 3*u: with a signal on u, the recorded y after each step is 3 * the signal at that step's start,
    and a second gain fed by y sees it in the same macro step (Gauss-Seidel)."""
    from cosim.signals import Sine

    system = System(components=(Component("a", gain_fmu.path, {"k": 3.0}), Component("b", gain_fmu.path, {"k": 2.0})),
                    connections=(Connection("a.y", "b.u"),), record=("a.y", "b.y"),
                    signals={"a.u": Sine(amplitude=1.0, omega=5.0)})
    r = simulate(system, SimulationConfig(stop_time=0.5, step=H))
    expected = 3.0 * np.sin(5.0 * np.concatenate([[0.0], r["time"][:-1]]))
    assert np.allclose(r["a.y"], expected, rtol=0, atol=1e-15)
    assert np.allclose(r["b.y"], 2.0 * expected, rtol=0, atol=1e-15)
