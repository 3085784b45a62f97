"""Ticks between grid points (cosim.master.event_points): a periodic clock whose interval or shift is not a whole
number of the step splits the macro step at the tick when every FMU can take variable steps (the record stays on
the grid; signals and connections are exchanged at the tick), else the run is refused by name before any instance
exists. Sampler3 (tests/support/fmi3_sampler.py: y = u at each tick of its constant 0.1 s clock, ticks counted;
z = 2 w unclocked) against its closed form, computed here in exact decimals."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import cosim.master.execution as execution
from cosim.errors import ConfigurationError
from cosim.master.algorithms import ALGORITHM_NAMES
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import FromCallable
from cosim.master.system import Component, Connection, System
from tests.support.fmi3_sampler import build_sampler_fmu
from tests.support.fmu_variants import model_description_variant

pytestmark = pytest.mark.gcc
INTERVAL = Fraction(1, 10)  # Sampler3's clock [s]


@pytest.fixture(scope="module")
def sampler(tmp_path_factory):
    return build_sampler_fmu(tmp_path_factory.mktemp("sampler"))


@pytest.fixture(scope="module")
def fixed_step_sampler(tmp_path_factory):
    return build_sampler_fmu(tmp_path_factory.mktemp("fixed_step_sampler"), variable_steps=False)


def run(system, stop_time, step, algorithm="gauss-seidel"):
    return simulate(system, SimulationConfig(stop_time=stop_time, step=step, algorithm=algorithm, progress=False))


def closed_form(step: Fraction, rows: int):
    """(ticks, y, z) at the rows t_n = n*step, n >= 1, with u = 10 t and w = t as signals: the row at t_n is
    recorded after the step to t_n, so it shows the ticks at t < t_n (k = 0 .. ceil(t_n / 0.1) - 1), y = u at the
    last of them and z = 2 w at the last communication point before t_n (t_{n-1} or a tick after it)."""
    ticks, y, z = [], [], []
    for n in range(1, rows):
        t, before = n * step, (n - 1) * step
        k = -(-t // INTERVAL)  # ceil: the ticks k*0.1 < t
        ticks.append(int(k))
        y.append(10.0 * float((k - 1) * INTERVAL))
        last_point = max([before] + [j * INTERVAL for j in range(int(k)) if before < j * INTERVAL < t])
        z.append(2.0 * float(last_point))
    return ticks, y, z


@pytest.mark.parametrize("algorithm", ALGORITHM_NAMES)
@pytest.mark.parametrize("step", ["0.03", "0.2", "0.07"])
def test_a_tick_between_grid_points_splits_the_step_there(sampler, step, algorithm):
    h = Fraction(step)
    system = System(components=(Component("s", sampler),), record=("s.ticks", "s.y", "s.z"),
                    signals={"s.u": FromCallable(lambda t: 10.0 * t), "s.w": FromCallable(lambda t: t)})
    stop = h * 20
    r = run(system, float(stop), float(h), algorithm)
    assert list(r["time"]) == [float(n * h) for n in range(21)]  # the record stays on the grid
    ticks, y, z = closed_form(h, 21)
    assert list(r["s.ticks"][1:]) == ticks and ticks[-1] == int(-(-stop // INTERVAL))
    assert list(r["s.y"][1:]) == y  # u sampled at the ticks themselves, between grid points
    if algorithm == "jacobi-exchange-after-step":  # its rows come after the exchange: z shows w(t_n) (base.py)
        z = [2.0 * float(n * h) for n in range(1, 21)]
    assert list(r["s.z"][1:]) == z  # the unclocked input set at the tick too: exchanged as at any point


def test_a_connection_is_exchanged_at_the_tick(sampler, fmi3_feedthrough_fmu):
    # the source's Float64 output is constant; the sampler ticks at 0.1 s inside every 0.2 s step: 5 ticks by 0.8 s
    system = System(components=(Component("src", fmi3_feedthrough_fmu.path, {"u_Float64": 3.0}),
                                 Component("s", sampler)),
                    connections=(Connection("src.y_Float64", "s.u"),), record=("s.y", "s.ticks"))
    r = run(system, 0.8, 0.2)
    assert list(r["s.ticks"]) == [0, 2, 4, 6, 8] and list(r["s.y"]) == [0.0, 3.0, 3.0, 3.0, 3.0]


def test_a_tick_on_every_grid_point_takes_no_extra_point(sampler, monkeypatch):
    seen = []
    original = execution.EventPoints.splitting

    def spy(self, take, between=None):
        def counted(n, t, h, t_end):
            seen.append((t, h))
            return take(n, t, h, t_end)
        return original(self, counted, between)

    monkeypatch.setattr(execution.EventPoints, "splitting", spy)
    run(System(components=(Component("s", sampler),), record=("s.ticks",)), 0.5, 0.05)
    assert [t for t, _ in seen] == [float(Fraction(n, 20)) for n in range(10)] and {h for _, h in seen} == {0.05}


def test_a_tick_off_the_grid_is_refused_before_any_instance_when_an_fmu_cannot_take_variable_steps(
        sampler, fixed_step_sampler, monkeypatch):
    made = []
    monkeypatch.setattr(execution, "instantiate", lambda *a, **k: made.append(a) or pytest.fail("instantiated"))
    system = System(components=(Component("s", sampler), Component("f", fixed_step_sampler)), record=("s.y",))
    with pytest.raises(ConfigurationError) as raised:
        run(system, 0.6, 0.03)
    assert str(raised.value) == (
        "s: clock tick has interval 0.1 s and shift 0.0 s, not whole numbers of the step 0.03 s, so it ticks between "
        "communication points; the master splits a step at such a tick only when every FMU can take variable steps "
        "in a single-rate system, and f cannot take variable steps (canHandleVariableCommunicationStepSize is "
        "false)")
    assert made == []


def test_an_fmi2_fmu_that_cannot_take_variable_steps_is_named_too(sampler, stair_fmu, tmp_path):
    fixed = model_description_variant(stair_fmu.path, tmp_path, 'canHandleVariableCommunicationStepSize="true"',
                                      'canHandleVariableCommunicationStepSize="false"')
    system = System(components=(Component("s", sampler), Component("stair", fixed)), record=("s.y",))
    with pytest.raises(ConfigurationError, match=r"^s: clock tick has interval 0\.1 s .* and stair cannot take "
                                                 r"variable steps \(canHandleVariableCommunicationStepSize is "
                                                 r"false\)$"):
        run(system, 0.6, 0.03)


def test_a_multi_rate_system_cannot_split_a_step(sampler, fmi3_feedthrough_fmu):
    system = System(components=(Component("s", sampler, step_multiple=2), Component("src", fmi3_feedthrough_fmu.path)),
                    record=("s.y",))
    with pytest.raises(ConfigurationError, match=r"^s: clock tick has interval 0\.1 s .* step 0\.06 s, .* and s "
                                                 r"steps every 2 macro steps \(step_multiple 2\)$"):
        run(system, 0.6, 0.03)


def test_on_the_grid_a_fixed_step_fmu_runs_as_before(fixed_step_sampler):
    # the must-fail case's FMU is not refused when its ticks fall on the grid (0.1 s on a 0.05 s step)
    r = run(System(components=(Component("f", fixed_step_sampler),), record=("f.ticks",)), 0.3, 0.05)
    assert list(r["f.ticks"]) == [0, 1, 1, 2, 2, 3, 3]


def test_ticks_on_the_integer_grid_do_not_drift():
    # 0.1 s ticks on the exact grid for 10**6 ticks: tick k is the float nearest k/10, never a sum of 0.1s
    from cosim.master.fmi.fmi3_clocks import PeriodicClock

    class Declared:
        name, valueReference, intervalVariability = "c", 1, "fixed"

    clock = PeriodicClock(Declared(), None)
    clock.set_period(0.1, 0.0)
    clock.restart(0.0)
    ks = np.array([1, 3, 7, 10, 999_999, 10**6])
    assert [clock.tick_time(int(k)) for k in ks] == [int(k) / 10 for k in ks]
    assert clock.tick_time(3) == 0.3 != 0.1 + 0.1 + 0.1
