"""Time events announced by nextEventTime (fmi3UpdateDiscreteStates) in Event Mode: the next communication point is
min(grid, ticks, nextEventTime) when every FMU can take variable steps (cosim.master.event_points), else the run
stops with a line naming the event. Stair3 (tests/support/fmi3_fmus.py: counter = floor(t/period), y =
counter*period, each event announced at the one before) run with Component.event_mode, against its closed form and
the closed form of the communication points."""
from __future__ import annotations

from fractions import Fraction

import pytest

import cosim.master.execution as execution
from cosim.errors import ConfigurationError
from cosim.master import fmi
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.system import Component, System
from tests.support.fmi3_sampler import build_sampler_fmu

pytestmark = pytest.mark.gcc


def run(system, stop_time, step):
    return simulate(system, SimulationConfig(stop_time=stop_time, step=step, progress=False))


def points_taken(monkeypatch) -> list:
    """(t, h) of every piece the loop takes, filled while a run goes."""
    seen, original = [], execution.EventPoints.splitting

    def spy(self, take, between=None):
        def counted(n, t, h, t_end):
            seen.append((t, h))
            return take(n, t, h, t_end)
        return original(self, counted, between)

    monkeypatch.setattr(execution.EventPoints, "splitting", spy)
    return seen


@pytest.mark.parametrize("period", ["0.25", "0.3", "0.04"])
def test_the_stair_in_event_mode_steps_to_each_time_event(fmi3_stair_fmu, monkeypatch, period):
    seen = points_taken(monkeypatch)
    p, h = Fraction(period), Fraction(1, 10)
    r = run(System(components=(Component("s", fmi3_stair_fmu.path, {"period": float(p)}, event_mode=True),),
                   record=("s.counter", "s.y")), 1.0, 0.1)
    counters = [int(n * h // p) for n in range(11)]  # floor(t/period) on the grid, exactly
    assert list(r["time"]) == [float(n * h) for n in range(11)]
    assert list(r["s.counter"]) == counters and list(r["s.y"]) == [c * float(p) for c in counters]
    events = {k * p for k in range(1, int(1 // p) + 1)}
    points = sorted({n * h for n in range(10)} | {e for e in events if e < 1})  # the grid and every event
    assert [t for t, _ in seen] == pytest.approx([float(x) for x in points], abs=1e-15)
    assert len(seen) == len(points)


def test_without_event_mode_the_stair_takes_the_grid_only(fmi3_stair_fmu):
    # as fmpy runs it (eventModeUsed = false): no Event Mode, the events handled inside fmi3DoStep; same rows
    r = run(System(components=(Component("s", fmi3_stair_fmu.path),), record=("s.counter",)), 1.0, 0.1)
    assert list(r["s.counter"]) == [int(n * Fraction(1, 10) // Fraction(1, 4)) for n in range(11)]


def test_the_adapter_never_steps_past_a_known_time_event(fmi3_stair_fmu):
    # driven alone, one do_step over four events: fmi3DoStep is called up to each of them, never past one
    instance = fmi.instantiate("s", fmi3_stair_fmu.path, event_mode=True)
    steps = []
    raw = instance._raw_do_step
    instance._raw_do_step = lambda t, h, prior: steps.append((t, h)) or raw(t, h, prior)
    try:
        instance.enter_initialization(0.0)
        instance.exit_initialization()
        assert instance.next_event == 0.25  # announced in the Event Mode fmi3ExitInitializationMode leaves
        instance.do_step(0.0, 1.0)
        assert steps == [(0.0, 0.25), (0.25, 0.25), (0.5, 0.25), (0.75, 0.25)]
        assert instance.discretes_out(["counter"]).get() == [4] and instance.next_event == 1.25
    finally:
        instance.free()


def test_a_time_event_between_grid_points_stops_the_run_when_an_fmu_cannot_take_variable_steps(fmi3_stair_fmu,
                                                                                             tmp_path):
    fixed = build_sampler_fmu(tmp_path, variable_steps=False)  # ticks on the grid: it runs, but cannot split
    system = System(components=(Component("s", fmi3_stair_fmu.path, event_mode=True), Component("f", fixed)),
                    record=("s.counter",))
    with pytest.raises(PartialResultError) as raised:
        run(system, 1.0, 0.1)
    assert str(raised.value) == (
        "s: its next event at t = 0.25 s falls between the communication points 0.2 and 0.3 s; the master splits a "
        "step there only when every FMU can take variable steps in a single-rate system, and f cannot take "
        "variable steps (canHandleVariableCommunicationStepSize is false)")
    assert list(raised.value.result["s.counter"]) == [0, 0, 0]  # the rows before it kept


def test_event_mode_is_refused_by_name_where_there_is_none(fmi3_feedthrough_fmu):
    with pytest.raises(ConfigurationError, match=r"^component 'f': its component asks for Event Mode but the FMU "
                                                 r"has no Event Mode \(hasEventMode is false\)$"):
        fmi.instantiate("f", fmi3_feedthrough_fmu.path, event_mode=True)


def test_a_system_file_asks_for_event_mode(fmi3_stair_fmu, tmp_path):
    from cosim.formats.system_file import SystemFileError, read_system_file

    path = tmp_path / "stair.yaml"
    path.write_text(f"components:\n  s: {{fmu: {fmi3_stair_fmu.path}, event_mode: true}}\n")
    assert read_system_file(path)[0].components[0].event_mode is True
    path.write_text(f"components:\n  s: {{fmu: {fmi3_stair_fmu.path}, event_mode: 1}}\n")
    with pytest.raises(SystemFileError, match=r"components\.s\.event_mode = 1 is not allowed; it must be true or "
                                              "false$"):
        read_system_file(path)


def test_an_fmi2_fmu_cannot_ask_for_event_mode(stair_fmu):
    with pytest.raises(ConfigurationError, match=r"^component 's': event_mode is true but StairFmu\.fmu is an FMI 2\.0 "
                                                 r"FMU run as co-simulation; Event Mode is FMI 3\.0 co-simulation's$"):
        fmi.instantiate("s", stair_fmu.path, event_mode=True)


def test_event_mode_is_not_written_to_an_ssp(fmi3_stair_fmu):
    from cosim.formats.ssp.writer import check_writable

    with pytest.raises(ValueError, match=r"^component s: event_mode = true cannot be written to an SSP"):
        check_writable(System(components=(Component("s", fmi3_stair_fmu.path, event_mode=True),)))
    check_writable(System(components=(Component("s", fmi3_stair_fmu.path),)))
