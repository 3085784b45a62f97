"""Periodic input clocks (cosim.master.fmi.fmi3_clocks) on Sampler3.fmu (tests/support/fmi3_sampler.py: y = u at
each tick of a constant 0.1 s clock, z = 2 w unclocked), against its closed form: the clock ticks at every 0.1 s
on a 0.05 s step, clocked inputs are sent at the ticks while unclocked ones in the same writer go at once (signals
and connections). (A step that does not divide the interval: tests/master/test_fmi3_clock_ticks_off_the_grid.py.
The clocked
PHD controller against the FMI 2.0 controller and an independent loop: tests/master/test_fmi3_co_simulation.py.)"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import FromCallable
from cosim.master.system import Component, Connection, System
from tests.support.fmi3_sampler import build_sampler_fmu

pytestmark = pytest.mark.gcc


@pytest.fixture(scope="module")
def sampler(tmp_path_factory):
    return build_sampler_fmu(tmp_path_factory.mktemp("sampler"))


def run(system, stop_time, step):
    return simulate(system, SimulationConfig(stop_time=stop_time, step=step, progress=False))


def test_the_clock_ticks_every_interval_on_a_finer_step(sampler):
    h = 0.05
    system = System(components=(Component("s", sampler),), record=("s.y", "s.ticks", "s.z"),
                    signals={"s.u": FromCallable(lambda t: 10.0 * t), "s.w": FromCallable(lambda t: t)})
    r = run(system, 1.0, h)
    t = r["time"][1:]
    ticks = np.floor((t - 1e-9) / 0.1).astype(int) + 1  # the ticks at 0, 0.1, ... before each row's time
    assert list(r["s.ticks"]) == [0, *ticks] and r["s.ticks"][-1] == 10
    assert np.array_equal(r["s.y"][1:], (ticks - 1).astype(float))  # u at the last tick: 10 * 0.1 * (ticks - 1)
    assert np.allclose(r["s.z"][1:], 2.0 * (t - h), rtol=0, atol=1e-15)  # the unclocked input goes at once


def test_clocked_and_unclocked_inputs_fed_by_one_writer(sampler, fmi3_feedthrough_fmu):
    system = System(components=(Component("src", fmi3_feedthrough_fmu.path, {"u_Float64": 3.0}),
                                 Component("s", sampler)),
                    connections=(Connection("src.y_Float64", "s.u"), Connection("src.y_Float64", "s.w")),
                    record=("s.y", "s.ticks", "s.z"))
    r = run(system, 0.3, 0.1)
    assert list(r["s.ticks"]) == [0, 1, 2, 3] and list(r["s.y"]) == [0.0, 3.0, 3.0, 3.0]
    assert set(r["s.z"]) == {6.0}


def test_event_handling_a_step_asks_for_is_done_at_its_end(sampler):
    system = System(components=(Component("s", sampler, {"t_event": 0.12}),), record=("s.events", "s.ticks"))
    r = run(system, 0.3, 0.05)
    # the step from 0.1 s reaches 0.12 s: its Event Mode at 0.15 s counts it, and ticking goes on
    assert list(r["s.events"]) == [0, 0, 0, 1, 1, 1, 1] and list(r["s.ticks"]) == [0, 1, 1, 2, 2, 3, 3]


def test_terminate_in_update_discrete_states_ends_the_run_with_its_rows(sampler):
    system = System(components=(Component("s", sampler, {"t_stop": 0.2}),), record=("s.ticks",))
    r = run(system, 1.0, 0.05)
    # the update at the tick of 0.2 s asks to end: no step from 0.2 s; the row at 0.2 s (recorded after the step to
    # it) stays the last, no second row at the same time (as for any terminate request that makes no progress)
    assert list(r["time"]) == [0.0, 0.05, 0.1, 0.15, 0.2] and list(r["s.ticks"]) == [0, 1, 1, 2, 2]
    (event,) = r.events
    assert event["event"] == "terminated" and event["component"] == "s" and event["time"] == 0.2


@pytest.mark.parametrize("counter, resolution, interval", [(3, 20, 0.15), (1, 10, 0.1)])
def test_a_clock_written_as_a_fraction_ticks_at_counter_over_resolution(sampler, tmp_path, counter, resolution,
                                                                        interval):
    """intervalCounter / resolution instead of intervalDecimal (FMI 3.0 allows either for a constant clock): the
    ticks at k * counter / resolution s, on a 0.05 s step."""
    import zipfile

    fraction = tmp_path / "Fraction3.fmu"
    with zipfile.ZipFile(sampler) as source, zipfile.ZipFile(fraction, "w") as copy:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                old = b'intervalDecimal="0.1" shiftDecimal="0.0"'
                assert old in data
                data = data.replace(old, f'intervalCounter="{counter}" resolution="{resolution}"'.encode())
            copy.writestr(item, data)
    h = 0.05
    system = System(components=(Component("s", fraction),), record=("s.y", "s.ticks"),
                    signals={"s.u": FromCallable(lambda t: t)})
    r = run(system, 0.9, h)
    n = np.arange(1, len(r["time"]))  # row n: after the step from (n - 1) h, the ticks at k * interval <= (n - 1) h
    ticks = [math.floor(Fraction(k - 1, 20) / Fraction(counter, resolution)) + 1 for k in n]
    assert list(r["s.ticks"]) == [0, *ticks] and ticks[-1] == math.floor(0.85 / interval + 1e-9) + 1
    assert np.array_equal(r["s.y"][1:], [float((m - 1) * Fraction(counter, resolution)) for m in ticks])
