"""Clock connections (Coupling.clock_links, cosim.master.fmi.fmi3_clocks, cosim.master.event_points): the output
clock `alarm` of Supervisor3 (it fires on a state event, at a_k = k*level/rate) activates the triggered input clock
`alarm` of Clocked3 (which also ticks its constant 0.1 s clock `tick`, sampling u = sup.x) at the same instant.
The supervisor declares mightReturnEarlyFromDoStep: where every FMU takes variable steps the master probes its step
and makes a_k a communication point, so no FMU steps past it; the ticks are results events. Held to the independent
loop on FMPy's low-level API of tests/fmus/test_fmi3_fmus_of_other_makers_clocks.py and to closed forms."""
from __future__ import annotations

import math
import zipfile
from fractions import Fraction

import numpy as np
import pytest

from cosim.errors import ConfigurationError
from cosim.master import fmi
from cosim.master.algorithms import ALGORITHM_NAMES
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.fmi.fmi3_clocks import ClockedSlave3
from cosim.master.system import Component, Connection, System
from tests.fmus.test_fmi3_fmus_of_other_makers_clocks import run as independent_loop
from tests.support.fmi3_sampler import build_sampler_fmu
from tests.support.fmu_variants import model_description_variant as variant

pytestmark = pytest.mark.gcc
H = Fraction(1, 20)  # [s] the master's step, the loop's grid
COLUMNS = ("sup.x", "sup.count", "ctrl.y", "ctrl.ticks", "ctrl.alarms", "ctrl.t_alarm")


def pair(ctrl, sup, level, *extra, connections=()):
    return System(components=(Component("sup", sup.path, {"level": level}), Component("ctrl", ctrl.path), *extra),
                  connections=(Connection("sup.alarm", "ctrl.alarm"), Connection("sup.x", "ctrl.u"), *connections),
                  record=COLUMNS)


def run(system, algorithm="jacobi-exchange-before-step", stop=1.0):
    return simulate(system, SimulationConfig(stop_time=stop, step=float(H), algorithm=algorithm, progress=False))


def alarms_at(level: float, stop: float = 1.0) -> list[float]:
    return [k * level for k in range(1, 10) if k * level <= stop + 1e-12]


@pytest.mark.parametrize("level", [0.35, 0.33, 0.3], ids=["alarm-on-grid", "alarm-between", "alarm-with-tick"])
def test_the_master_equals_the_independent_clocked_loop(fmi3_clocked_fmu, fmi3_supervisor_fmu, level):
    ours = run(pair(fmi3_clocked_fmu, fmi3_supervisor_fmu, level))
    theirs = independent_loop(fmi3_clocked_fmu, fmi3_supervisor_fmu, level=level)  # rows after each instant's events
    for n in range(1, len(ours)):
        t = float(n * H)
        at = theirs[np.isclose(theirs[:, 0], t, rtol=0, atol=1e-12)][-1]  # the supervisor: its events at t done
        before = theirs[theirs[:, 0] < t - 1e-12][-1]  # the controller: its events at t come with the next step
        assert ours["time"][n] == t
        assert (ours["sup.x"][n], ours["sup.count"][n]) == pytest.approx((at[1], at[2]), abs=1e-12), t
        assert [ours[c][n] for c in COLUMNS[2:]] == pytest.approx(list(before[3:]), abs=1e-12), t
    events = [e for e in ours.events if e["event"] == "clock"]
    assert [e["time"] for e in events] == pytest.approx(alarms_at(level), abs=1e-12)
    assert {(e["component"], e["clock"]) for e in events} == {("sup", "alarm")}


@pytest.mark.parametrize("algorithm", ALGORITHM_NAMES)
@pytest.mark.parametrize("level", [0.35, 0.33, 0.3])
def test_every_algorithm_activates_the_alarm_at_its_instant(fmi3_clocked_fmu, fmi3_supervisor_fmu, level,
                                                            algorithm):
    r = run(pair(fmi3_clocked_fmu, fmi3_supervisor_fmu, level), algorithm)
    alarms = alarms_at(level)
    for n in range(1, len(r)):
        t = float(n * H)
        passed = [a for a in alarms if a < t - 1e-12]  # the controller's alarms before the row's instant
        assert r["ctrl.alarms"][n] == len(passed) and r["sup.count"][n] == math.floor(t / level + 1e-9), t
        assert r["ctrl.t_alarm"][n] == pytest.approx(passed[-1] if passed else -1.0, abs=1e-12), t
        assert r["ctrl.ticks"][n] == -(-n * H // Fraction(1, 10))  # ticks k*0.1 < t


def test_no_fmu_steps_past_an_alarm(fmi3_clocked_fmu, fmi3_supervisor_fmu, monkeypatch):
    steps = []
    original = ClockedSlave3._step

    def spy(self, t, h):
        steps.append((self.name, t, t + h))
        return original(self, t, h)

    monkeypatch.setattr(ClockedSlave3, "_step", spy)
    run(pair(fmi3_clocked_fmu, fmi3_supervisor_fmu, 0.33))
    for a in alarms_at(0.33):
        assert not [s for s in steps if s[1] < a - 1e-12 and s[2] > a + 1e-12], a  # nobody steps across it
        assert {name for name, _, end in steps if abs(end - a) < 1e-12} == {"sup", "ctrl"}  # both stop at it
    assert max(end for _, _, end in steps) == 1.0


def test_without_early_return_the_alarm_is_late(fmi3_clocked_fmu, fmi3_supervisor_fmu, tmp_path):
    """Must-fail twin: an FMU that cannot take variable steps keeps the master from splitting steps, so the
    supervisor runs without early return and its alarm at 0.33 s comes at the step's end, 0.35 s."""
    fixed = build_sampler_fmu(tmp_path, variable_steps=False)
    r = run(pair(fmi3_clocked_fmu, fmi3_supervisor_fmu, 0.33, Component("f", fixed)))
    assert [e["time"] for e in r.events] == pytest.approx([0.35, 0.7, 1.0], abs=1e-12)
    assert r["ctrl.t_alarm"][-1] == pytest.approx(0.7, abs=1e-12) and abs(r["ctrl.t_alarm"][8] - 0.33) > 1e-3


@pytest.mark.parametrize("source, target, says", [
    ("sup.alarm", "ctrl.u", "connection sup.alarm -> ctrl.u: a Clock output and a Float64 input; a clock connection "
                            "joins an output Clock to a triggered input Clock"),
    ("sup.x", "ctrl.alarm", "connection sup.x -> ctrl.alarm: a Float64 output and a Clock input; a clock "
                            "connection joins an output Clock to a triggered input Clock"),
    ("sup.alarm", "ctrl.tick", "connection sup.alarm -> ctrl.tick: the input Clock is a constant clock; an output "
                               "Clock activates a triggered input Clock only (the master ticks periodic ones itself)"),
])
def test_a_wrong_clock_connection_is_named_with_both_ends(fmi3_clocked_fmu, fmi3_supervisor_fmu, source, target,
                                                          says):
    system = System(components=(Component("sup", fmi3_supervisor_fmu.path), Component("ctrl", fmi3_clocked_fmu.path)),
                    connections=(Connection(source, target),), record=("ctrl.ticks",))
    with pytest.raises(ConfigurationError) as raised:
        run(system)
    assert str(raised.value) == says


@pytest.mark.parametrize("kind, old, new, says", [
    ("clocked", 'name="alarm"', 'name="alarm"', None),
    ("clocked", 'intervalVariability="triggered"', 'intervalVariability="countdown"',
     "whose clock alarm is a countdown input clock"),
    ("clocked", 'intervalVariability="triggered"', 'intervalVariability="changing"',
     "whose clock alarm is a changing input clock"),
    ("supervisor", 'intervalVariability="triggered"', 'intervalVariability="constant" intervalDecimal="0.1"',
     "whose clock alarm is a constant output clock"),
])
def test_countdown_changing_and_periodic_output_clocks_are_refused_by_name(request, tmp_path, kind, old, new, says):
    fmu = request.getfixturevalue(f"fmi3_{kind}_fmu").path
    path = variant(fmu, tmp_path, old, new)
    if says is None:  # the copy itself runs: what is refused is the clock's kind
        fmi.instantiate("c", path).free()
        return
    with pytest.raises(ConfigurationError) as raised:
        fmi.instantiate("c", path)
    assert says in str(raised.value) and "countdown and changing clocks are refused" in str(raised.value)


def test_a_clock_connection_goes_through_an_ssp_and_a_system_file(fmi3_clocked_fmu, fmi3_supervisor_fmu, tmp_path):
    from cosim.formats.ssp.reader import read_ssp
    from cosim.formats.ssp.writer import write_ssp
    from cosim.formats.system_file import read_system_file

    system = pair(fmi3_clocked_fmu, fmi3_supervisor_fmu, 0.33)
    write_ssp(system, tmp_path / "pair.ssp")
    with zipfile.ZipFile(tmp_path / "pair.ssp") as archive:
        ssd = archive.read("SystemStructure.ssd").decode()
    assert '<ssd:Connector name="alarm" kind="output" />' in ssd and '<ssd:Connector name="alarm" kind="input" />' in ssd
    read = read_ssp(tmp_path / "pair.ssp", tmp_path / "fmus")
    assert [(c.source, c.target) for c in read.connections] == [("sup.alarm", "ctrl.alarm"), ("sup.x", "ctrl.u")]
    from_ssp = run(System(components=read.components, connections=read.connections, record=COLUMNS))
    (tmp_path / "pair.yaml").write_text(
        f"components:\n  sup: {{fmu: {fmi3_supervisor_fmu.path}, start: {{level: 0.33}}}}\n"
        f"  ctrl: {{fmu: {fmi3_clocked_fmu.path}}}\n"
        "connections:\n  - {from: sup.alarm, to: ctrl.alarm}\n  - {from: sup.x, to: ctrl.u}\n"
        f"record: [{', '.join(COLUMNS)}]\n")
    from_file = run(read_system_file(tmp_path / "pair.yaml")[0])
    direct = run(system)
    for r in (from_ssp, from_file):
        assert r.tobytes() == direct.tobytes() and r.events == direct.events
    assert abs(direct["ctrl.t_alarm"][-1] - 0.99) < 1e-12  # the third alarm, before the last row


def test_a_scheduled_execution_fmu_is_refused_by_name(fmi3_clocked_fmu, tmp_path):
    old = ('<CoSimulation modelIdentifier="Clocked3" canHandleVariableCommunicationStepSize="true"\n'
           '    canGetAndSetFMUState="true" canSerializeFMUState="true"\n'
           '    hasEventMode="true" mightReturnEarlyFromDoStep="false"\n'
           '    canReturnEarlyAfterIntermediateUpdate="false"\n'
           '    providesIntermediateUpdate="false"/>')
    path = variant(fmi3_clocked_fmu.path, tmp_path, old, '<ScheduledExecution modelIdentifier="Clocked3"/>')
    with pytest.raises(ConfigurationError) as raised:
        run(System(components=(Component("c", path),)))
    assert "is an FMI 3.0 scheduled-execution FMU (FMI 3.0 runs as co-simulation or model exchange)" in str(raised.value)
