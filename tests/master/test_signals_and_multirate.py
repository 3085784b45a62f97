"""External signals land on the integer grid and reach the FMU held over each step; multi-rate components step
every n-th macro step with n times the step."""
import math

from fractions import Fraction

import numpy as np
import pytest

from tests.support.closed_loop import closed_loop
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import Chirp, Constant, FromCallable, Ramp, Sine, Step, Table, signal_from_dict
from cosim.master.system import Component, System


def through_controller(controller_fmu, signal, stop=1.0, h=0.1):
    """PD with k = 1, b = 0 and q = 0: tau after step n is q_des(t_n)."""
    system = System(components=(Component("ctrl", controller_fmu.path, {"law": 2, "k": 1.0}),),
                    signals={"ctrl.q_des": signal}, record=("ctrl.tau",))
    r = simulate(system, SimulationConfig(stop_time=stop, step=h))
    return r["time"], r["ctrl.tau"]


def test_a_step_between_float_grid_points_lands_on_its_grid_point(controller_fmu):
    t, tau = through_controller(controller_fmu, Step(time=0.3, after=2.0))
    assert list(tau) == [0.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]  # set at t3 = 0.3, seen after step 3


@pytest.mark.parametrize("signal,expected", [
    (Constant(1.5), lambda t: 1.5),
    (Ramp(slope=2.0, start_time=0.2, offset=-1.0, duration=0.5), lambda t: -1.0 + 2.0 * min(max(t - 0.2, 0), 0.5)),
    (Sine(amplitude=0.5, omega=7.0, phase=0.3, offset=0.1), lambda t: 0.1 + 0.5 * math.sin(7.0 * t + 0.3)),
    (FromCallable(lambda t: t ** 2), lambda t: t ** 2),
])
def test_signals_are_sampled_at_the_step_start(controller_fmu, signal, expected):
    t, tau = through_controller(controller_fmu, signal)
    assert tau[1:] == pytest.approx([expected(x) for x in t[:-1]], rel=1e-14, abs=1e-15)


def test_linear_chirp_phase_and_frequency():
    c = Chirp(amplitude=4.0, omega0=4.0, omega1=40.0, duration=10.0)
    t = np.linspace(0.0, 10.0, 20001)
    phase = 4.0 * t + 0.5 * 36.0 / 10.0 * t ** 2
    assert np.allclose([c(x) for x in t], 4.0 * np.sin(phase), rtol=0, atol=1e-12)
    assert c.omega(0.0) == 4.0 and c.omega(10.0) == 40.0 and c.omega(5.0) == 22.0
    assert c(10.5) == 0.0 and c(-1.0) == 0.0


def test_exponential_chirp_frequency_is_the_derivative_of_its_phase():
    c = Chirp(amplitude=1.0, omega0=4.0, omega1=40.0, duration=10.0, sweep="exponential")
    assert c.omega(5.0) == pytest.approx(4.0 * math.sqrt(10.0), rel=1e-14)
    # phase(t) = omega0 / r (e^(r t) - 1); its derivative at 5 s by central differences equals omega(5)
    r = math.log(10.0) / 10.0
    phase = lambda x: 4.0 / r * math.expm1(r * x)  # noqa: E731
    assert (phase(5.0 + 1e-6) - phase(5.0 - 1e-6)) / 2e-6 == pytest.approx(c.omega(5.0), rel=1e-8)
    assert c(5.0) == pytest.approx(math.sin(phase(5.0)), abs=1e-12)


def test_tables_hold_or_interpolate(tmp_path):
    csv = tmp_path / "tau.csv"
    csv.write_text("time,tau\n0.0,1.0\n0.5,3.0\n1.0,-1.0\n")
    hold = signal_from_dict({"kind": "table", "csv": "tau.csv", "column": "tau"}, base_dir=tmp_path)
    linear = Table.from_csv(csv, interpolation="linear")
    assert [hold(x) for x in (-1.0, 0.0, 0.49, 0.5, 0.99, 2.0)] == [1.0, 1.0, 1.0, 3.0, 3.0, -1.0]
    assert [linear(x) for x in (-1.0, 0.25, 0.75, 2.0)] == pytest.approx([1.0, 2.0, 1.0, -1.0], abs=1e-15)


def test_signal_from_dict_refuses_unknown_kinds():
    with pytest.raises(ValueError, match="signal kind = 'square' is not known"):
        signal_from_dict({"kind": "square"})


CTRL = dict(k=1288.0835, beta=0.5658, delta=0.003, nu=0.001)
PLANT = dict(J=15.0, sea_wn=0.0, sea_delay=0.0)


def loop(controller_fmu, plant_fmu, ctrl_multiple=1, plant_multiple=1):
    system = closed_loop(controller_fmu, plant_fmu, CTRL, PLANT)
    ctrl, plant = system.components
    return System(components=(Component(ctrl.name, ctrl.fmu, ctrl.start_values, ctrl_multiple),
                              Component(plant.name, plant.fmu, plant.start_values, plant_multiple)),
                  connections=system.connections, record=system.record, signals={"ctrl.q_des": Step(0.0, 1.0)})


@pytest.mark.parametrize("h,ctrl_multiple,plant_multiple", [(1e-4, 10, 1), (1e-4, 1, 10)],
                         ids=["1 kHz controller on 10 kHz plant", "10 kHz controller on 1 kHz plant"])
def test_multirate_equals_the_single_rate_loop_on_the_slow_grid(controller_fmu, plant_fmu, h, ctrl_multiple,
                                                                plant_multiple):
    """The controller only sees held samples, so both split-rate loops equal the 1 kHz loop at its grid points."""
    single = simulate(loop(controller_fmu, plant_fmu), SimulationConfig(stop_time=2.0, step=1e-3))
    multi = simulate(loop(controller_fmu, plant_fmu, ctrl_multiple, plant_multiple),
                     SimulationConfig(stop_time=2.0, step=h, record_every=10))
    assert multi["time"].tolist() == single["time"].tolist() == [float(Fraction(n, 1000)) for n in range(len(multi))]
    assert np.max(np.abs(multi["plant.q"] - single["plant.q"])) < 1e-11
    if ctrl_multiple > 1:  # the fast plant moved in between, the slow controller's torque did not
        fine = simulate(loop(controller_fmu, plant_fmu, ctrl_multiple, plant_multiple),
                        SimulationConfig(stop_time=0.02, step=h))
        assert np.all(fine["ctrl.tau"][1:10] == fine["ctrl.tau"][1]) and np.ptp(fine["plant.q"][1:11]) > 0


def test_a_multiple_that_does_not_divide_the_run_is_refused(controller_fmu, plant_fmu):
    with pytest.raises(ValueError, match="step_multiple = 7 does not divide the 100 macro steps"):
        simulate(loop(controller_fmu, plant_fmu, 7, 1), SimulationConfig(stop_time=0.1, step=1e-3))
