"""Bad systems and failing FMUs give an error naming component, variable and time; rows so far are kept."""
import numpy as np
import pytest

from tests.support.closed_loop import closed_loop
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.fmi.fmi2_cs import FmuSlave
from cosim.errors import SimulationError
from cosim.master.system import Component, Connection, System

CONFIG = SimulationConfig(stop_time=0.05, step=1e-3)


def two(controller_fmu, plant_fmu, *connections):
    return System(components=(Component("ctrl", controller_fmu.path), Component("plant", plant_fmu.path)),
                  connections=tuple(Connection(a, b) for a, b in connections))


@pytest.mark.parametrize("connection,message", [
    (("plant.angle", "ctrl.q"), "component 'plant' has no variable 'angle'"),
    (("plant.q", "ctrl.tau"), "ctrl.tau has causality output, not input"),
    (("plant.q", "ctrl.k"), "ctrl.k has causality parameter, not input"),
    (("arm.q", "ctrl.q"), "no component named 'arm'"),
    (("plant.q", "ctrl.qd"), "unit 'rad' does not match 'rad/s'"),
])
def test_bad_connection_is_refused_by_name(controller_fmu, plant_fmu, connection, message):
    with pytest.raises(SimulationError, match=message.replace("(", r"\(")):
        simulate(two(controller_fmu, plant_fmu, connection), CONFIG)


def test_input_connected_twice_is_refused(controller_fmu, plant_fmu):
    with pytest.raises(SimulationError, match="input ctrl.q is connected twice"):
        simulate(two(controller_fmu, plant_fmu, ("plant.q", "ctrl.q"), ("plant.q_meas", "ctrl.q")), CONFIG)


def test_a_refused_input_ends_the_run_as_the_fmu_asks_with_time_and_rows(controller_fmu, plant_fmu):
    """A diverging loop: the controller's torque overflows and the plant refuses the infinite input (Discard,
    which pythonfmu always marks fmi2Terminated: the FMU asks to end the run). The rows so far are the result and
    the event carries the FMU's own message."""
    system = closed_loop(controller_fmu, plant_fmu, dict(q_des=1.0, law=2, k=1e200), dict(J=1e-100, sea_wn=0.0,
                                                                                          sea_delay=0.0))
    rows = simulate(system, SimulationConfig(stop_time=1.0, step=1e-3))
    (event,) = rows.events
    assert event["event"] == "terminated" and event["component"] == "plant", event
    assert event["step_start"] == pytest.approx(0.001)
    assert "input tau_cmd = -inf is not finite" in event["message"], event  # the FMU's own log names the variable
    assert len(rows) == 2 and rows["time"][-1] == pytest.approx(0.001) and np.isfinite(rows["time"]).all()
    # the same process runs the next simulation
    ok = simulate(closed_loop(controller_fmu, plant_fmu, dict(q_des=1.0), {}), CONFIG)
    assert len(ok) == 51


def faulty_system(faulty_fmu, signal_source_fmu, mode):
    return System(components=(Component("src", signal_source_fmu.path),
                              Component("bad", faulty_fmu.path, {"mode": mode, "fail_at": 3}),
                              Component("sink", faulty_fmu.path)),
                  connections=(Connection("src.q", "bad.u"), Connection("bad.y", "sink.u")), record=("bad.y",))


@pytest.mark.parametrize("mode,message", [
    (2, "bad: fmi2DoStep returned Fatal at t = 0.003 s"),
    (3, "bad.y is NaN at t = 0.004 s"),
], ids=["raises", "nan output"])
def test_faults_stop_the_run_free_every_instance_and_keep_the_rows(faulty_fmu, signal_source_fmu, monkeypatch,
                                                                  mode, message):
    freed = []
    real_free = FmuSlave.free
    monkeypatch.setattr(FmuSlave, "free", lambda self: (freed.append(self.name), real_free(self)))
    with pytest.raises(PartialResultError) as caught:
        simulate(faulty_system(faulty_fmu, signal_source_fmu, mode), SimulationConfig(stop_time=0.01, step=1e-3))
    assert message in str(caught.value), str(caught.value)
    if mode == 2:
        assert "deliberate failure at step 3" in str(caught.value)  # the FMU's traceback message reaches the user
    assert sorted(freed) == ["bad", "sink", "src"]
    assert list(caught.value.result["time"]) == pytest.approx([0.0, 0.001, 0.002, 0.003][: len(caught.value.result)])
    assert len(caught.value.result) >= 3


def test_integer_output_to_real_input_is_a_type_mismatch(faulty_fmu, controller_fmu):
    system = System(components=(Component("bad", faulty_fmu.path), Component("ctrl", controller_fmu.path)),
                    connections=(Connection("bad.count", "ctrl.q"),))
    with pytest.raises(SimulationError, match="an Integer output can only feed an input of the same type, not Real"):
        simulate(system, CONFIG)


def test_many_fatal_runs_leave_the_process_healthy(faulty_fmu, signal_source_fmu, controller_fmu, plant_fmu):
    """pythonfmu 0.7.0 releases a failed slave's references twice (once on the exception, once on free), and the
    master used to call fmi2Terminate on the dropped slave: both corrupted memory and crashed a later garbage
    collection. survives_exceptions balances the first, the master frees failed instances without terminating."""
    import gc

    bad_beta = closed_loop(controller_fmu, plant_fmu, dict(beta=2.0), {})
    for _ in range(30):
        with pytest.raises(PartialResultError, match="Fatal"):
            simulate(faulty_system(faulty_fmu, signal_source_fmu, 2), SimulationConfig(stop_time=0.01, step=1e-3))
        with pytest.raises(PartialResultError, match="beta = 2.0 is outside the allowed range"):
            simulate(bad_beta, CONFIG)
        gc.collect()
    assert len(simulate(faulty_system(faulty_fmu, signal_source_fmu, 0), CONFIG)) == 51


@pytest.mark.parametrize("status,label", [(3, "Error"), (4, "Fatal")])
def test_fmu_returning_error_or_fatal_stops_the_run(status_fmu, signal_source_fmu, monkeypatch, status, label):
    """A C FMU (pythonfmu has no path to fmi2Error) fails at its 4th step; its own log message reaches the user."""
    freed = []
    real_free = FmuSlave.free
    monkeypatch.setattr(FmuSlave, "free", lambda self: (freed.append(self.name), real_free(self)))
    system = System(components=(Component("src", signal_source_fmu.path),
                                Component("c", status_fmu.path, {"status_at_fail": status})),
                    connections=(Connection("src.q", "c.u"),), record=("c.y",))
    with pytest.raises(PartialResultError) as caught:
        simulate(system, CONFIG)
    message = str(caught.value)
    assert message.startswith(f"c: fmi2DoStep returned {label} at t = 0.003 s"), message
    assert f"StatusFmu c: deliberate status {status} at step 3" in message, message
    assert sorted(freed) == ["c", "src"] and len(caught.value.result) == 4
    assert len(simulate(system.__class__(components=system.components[:1]), CONFIG)) == 51  # the process goes on


def test_an_instance_that_cannot_be_created_is_reported_with_the_fmus_reason(status_fmu, signal_source_fmu,
                                                                            monkeypatch):
    freed = []
    real_free = FmuSlave.free
    monkeypatch.setattr(FmuSlave, "free", lambda self: (freed.append(self.name), real_free(self)))
    system = System(components=(Component("src", signal_source_fmu.path), Component("refuse", status_fmu.path)))
    with pytest.raises(SimulationError, match="component 'refuse': fmi2Instantiate failed: StatusFmu: instance "
                                              "name refuse refused"):
        simulate(system, CONFIG)
    assert freed == ["src"]
