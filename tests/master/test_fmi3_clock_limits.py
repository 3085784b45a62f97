"""The bound on communication points counts the clocks' ticks (cosim.master.event_points): the grid's points plus
every periodic clock's ticks off the grid may not exceed time_grid.MAX_STEPS, refused in one line before any
instance for a declared (constant) interval and before the first step for a fixed one (read in Initialization
Mode); the pieces a run takes at events nobody declared (an output clock firing) are counted as they come. Clock
connections in a cycle, a self-loop too, are refused by name before any instance.

The counts are held to a brute-force enumeration of the ticks in exact fractions, not to the master's own output."""
from __future__ import annotations

from fractions import Fraction

import pytest

import cosim.master.event_points as event_points
import cosim.master.execution as execution
from cosim.errors import ConfigurationError
from cosim.master.event_points import clock_cycle_problem, extra_points, find_cycle
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.system import Component, Connection, System
from cosim.platform.model_description import read_model_description
from tests.support.fmi3_fixtures import controller_clocked_fmu, plant_fmi3_fmu  # noqa: F401 - fixtures
from tests.support.fmi3_sampler import build_sampler_fmu
from tests.support.fmu_variants import model_description_variant as variant

pytestmark = pytest.mark.gcc
LIMIT = 10_000_000


@pytest.fixture(scope="module")
def sampler(tmp_path_factory):
    return build_sampler_fmu(tmp_path_factory.mktemp("sampler"))


def run(system, stop_time, step):
    return simulate(system, SimulationConfig(stop_time=stop_time, step=step, progress=False))


def brute_force(interval: str, shift: str, start: str, stop: str, step: str) -> int:
    """The ticks in [start, stop] off the grid, enumerated one by one."""
    i, s, t0, t1, h = map(Fraction, (interval, shift, start, stop, step))
    count, k = 0, 0
    while t0 + s + k * i <= t1:
        count += ((s + k * i) / h).denominator != 1
        k += 1
    return count


@pytest.mark.parametrize("interval, shift, start, stop, step", [
    ("0.1", "0", "0", "0.6", "0.03"), ("0.07", "0.01", "0", "1", "0.05"), ("0.3", "0.15", "0.2", "3.1", "0.05"),
    ("0.001", "0", "0", "0.01", "0.001"), ("1e-4", "3e-5", "0", "0.01", "0.0015"), ("2.5", "0", "0", "1", "0.1"),
    ("0.125", "0.0625", "1", "4", "0.2"), ("0.7", "0", "0", "0.5", "0.1")])
def test_the_ticks_off_the_grid_are_counted_exactly(interval, shift, start, stop, step):
    got = extra_points(*(Fraction(x) for x in (interval, shift, start, stop, step)))
    assert got == brute_force(interval, shift, start, stop, step)


def test_the_count_of_a_tiny_interval_is_exact_without_enumerating():
    # ticks k = 0 .. 6e299 in [0, 0.6]; on the grid of 0.03 every 3e298-th: 21 of them
    assert extra_points(Fraction(1, 10 ** 300), Fraction(0), Fraction(0), Fraction(6, 10), Fraction(3, 100)) \
        == 6 * 10 ** 299 + 1 - 21


def test_a_declared_tiny_interval_is_refused_before_any_instance(sampler, tmp_path, monkeypatch):
    tiny = variant(sampler, tmp_path, 'intervalDecimal="0.1"', 'intervalDecimal="1e-300"')
    monkeypatch.setattr(execution, "instantiate", lambda *a, **k: pytest.fail("instantiated"))
    system = System(components=(Component("s", tiny),), record=("s.y",))
    with pytest.raises(ConfigurationError, match=r"^s: clock tick has interval 1e-300 s \(shift 0\.0 s\), so from "
                                                 r"0\.0 to 0\.6 s it ticks about 6\.000e\+299 times between the grid "
                                                 r"points; with the 20 macro steps .* at most 10000000 \(1e\+07\) "
                                                 r"per run"):
        run(system, 0.6, 0.03)


def test_the_bound_is_the_grid_plus_the_ticks(sampler, tmp_path, monkeypatch):
    """Sampler3 ticks at k*0.1, 7 ticks in [0, 0.6], 3 on the grid of 0.03 (0, 0.3, 0.6): 20 + 4 points."""
    monkeypatch.setattr(event_points, "MAX_STEPS", 24)
    system = System(components=(Component("s", sampler),), record=("s.y",))
    assert len(run(system, 0.6, 0.03)) == 21
    monkeypatch.setattr(event_points, "MAX_STEPS", 23)
    monkeypatch.setattr(execution, "instantiate", lambda *a, **k: pytest.fail("instantiated"))
    with pytest.raises(ConfigurationError, match=r"ticks 4 times between the grid points; with the 20 macro "
                                                 r"steps that is 24 communication points, at most 23"):
        run(system, 0.6, 0.03)


@pytest.mark.parametrize("period", ["1e-300", "1e-10"])
def test_a_fixed_tiny_interval_is_refused_before_the_first_step(controller_clocked_fmu, plant_fmi3_fmu,
                                                                  monkeypatch, period):
    system = System(components=(Component("ctrl", controller_clocked_fmu.path, {"sample_period": float(period)}),
                                Component("plant", plant_fmi3_fmu.path)),
                    connections=(Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
                                 Connection("ctrl.tau", "plant.tau_cmd")), record=("plant.q", "ctrl.tau"))
    calls = []
    monkeypatch.setattr(event_points.EventPoints, "splitting",
                        lambda self, take, between=None: calls.append(1) or pytest.fail("stepped"))
    with pytest.raises(ConfigurationError, match=rf"^ctrl: clock sample has interval {period} s \(shift 0\.0 s\), "
                                                 r"so from 0\.0 to 0\.01 s it ticks .* at most 10000000"):
        run(system, 0.01, 0.001)
    assert not calls


def test_events_nobody_declared_are_counted_as_they_come(fmi3_clocked_fmu, fmi3_supervisor_fmu, monkeypatch):
    """Supervisor3's alarm fires at 0.33, 0.66, 0.99 (between the 0.05 s grid points): 20 + 3 points."""
    system = System(components=(Component("sup", fmi3_supervisor_fmu.path, {"level": 0.33}),
                                Component("ctrl", fmi3_clocked_fmu.path)),
                    connections=(Connection("sup.alarm", "ctrl.alarm"), Connection("sup.x", "ctrl.u")),
                    record=("ctrl.alarms",))
    monkeypatch.setattr(event_points, "MAX_STEPS", 23)
    assert run(system, 1.0, 0.05)["ctrl.alarms"][-1] == 3
    monkeypatch.setattr(event_points, "MAX_STEPS", 22)
    with pytest.raises(PartialResultError, match=r"^the run passed 22 .* communication points at t = 0\.99"):
        run(system, 1.0, 0.05)


# clock connections in a cycle

@pytest.fixture(scope="module")
def two_way(fmi3_supervisor_fmu, tmp_path_factory):
    """Supervisor3 with a triggered input clock `trig` too (the model description only: refused before it runs)."""
    alarm = '<Clock name="alarm" valueReference="5"'
    text = ('<Clock name="trig" valueReference="99" causality="input" variability="discrete" '
            'intervalVariability="triggered"/>\n    ' + alarm)
    return variant(fmi3_supervisor_fmu.path, tmp_path_factory.mktemp("two_way"), alarm, text)


@pytest.mark.parametrize("links, named", [
    ([("a.alarm", "a.trig")], "a.alarm -> a.trig"),
    ([("a.alarm", "b.trig"), ("b.alarm", "a.trig")], "a.alarm -> b.trig, b.alarm -> a.trig"),
    ([("b.alarm", "c.trig"), ("a.alarm", "b.trig"), ("c.alarm", "a.trig")],
     "b.alarm -> c.trig, c.alarm -> a.trig, a.alarm -> b.trig")])
def test_a_clock_cycle_is_refused_before_any_instance_naming_its_connections(two_way, monkeypatch, links, named):
    monkeypatch.setattr(execution, "instantiate", lambda *a, **k: pytest.fail("instantiated"))
    system = System(components=tuple(Component(n, two_way) for n in "abc"),
                    connections=tuple(Connection(s, t) for s, t in links), record=("a.x",))
    with pytest.raises(ConfigurationError) as refused:
        run(system, 1.0, 0.05)
    assert str(refused.value) == (f"the clock connections form a cycle: {named}; this master activates clocks in the "
                                  "order of their connections (sources first), so no clock connection may lead back "
                                  "to its own component")


def test_a_chain_of_clock_connections_is_no_cycle(two_way):
    md = read_model_description(two_way)
    system = System(components=tuple(Component(n, two_way) for n in "abc"),
                    connections=(Connection("a.alarm", "b.trig"), Connection("b.alarm", "c.trig"),
                                 Connection("a.alarm", "c.trig")))
    assert clock_cycle_problem(system, dict.fromkeys("abc", md)) is None
    assert find_cycle([(1, 2), (2, 3), (1, 3)]) == []
    assert find_cycle([(1, 2), (2, 3), (3, 2)]) == [1, 2]
    assert find_cycle([(1, 1)]) == [0]
