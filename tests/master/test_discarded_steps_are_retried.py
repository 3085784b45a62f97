"""A discarded macro step is rolled back and retaken in smaller substeps when every component can save its
state (opt-in, bounded), and the result records it; otherwise the run stops with an error. StairFmu (C) discards
without asking to terminate; pythonfmu sets fmi2Terminated with every Discard, so its FMUs are never retried."""
import zipfile

import numpy as np
import pytest

from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.signals import Sine
from cosim.errors import ConfigurationError
from cosim.master.system import Component, Connection, System

H = 1e-3
U = Sine(amplitude=1.0, omega=50.0)


def chain(stair_path, max_step):
    """src (healthy) -> bad (discards steps longer than max_step from its 4th step on) -> sink."""
    return System(components=(Component("src", stair_path),
                              Component("bad", stair_path, {"discard_from": 3, "max_step": max_step}),
                              Component("sink", stair_path)),
                  connections=(Connection("src.y", "bad.u"), Connection("bad.y", "sink.u")),
                  record=("bad.y", "src.counter", "bad.no_set_prior"), signals={"src.u": U})


def test_discarded_steps_are_retaken_in_substeps_and_recorded(stair_fmu):
    r = simulate(chain(stair_fmu.path, 3e-4), SimulationConfig(stop_time=10 * H, step=H, discard_retries=3))
    # steps 0-2 whole; from step 3 on halves (5e-4) are still too long, quarters pass
    assert [e["substeps"] for e in r.events] == [4] * 7 and [e["time"] for e in r.events] == pytest.approx(
        [n * H for n in range(3, 10)])
    assert "bad: fmi2DoStep returned Discard at t = 0.003 s" in r.events[0]["reason"]
    # src stepped before bad failed; rolled back, it counts only the steps that were kept (else 9, 15, ...)
    assert list(r["src.counter"]) == [0, 1, 2, 3, 7, 11, 15, 19, 23, 27, 31]
    # y holds the input of the last substep: the signal at t + 3h/4 for retried steps, at t otherwise
    starts = [n * H for n in range(3)] + [n * H + 0.75 * H for n in range(3, 10)]
    assert np.allclose(r["bad.y"][1:], [U(t) for t in starts], rtol=0, atol=1e-15)
    assert np.all(r["bad.no_set_prior"][1:] == 0)  # a rollback may follow every step: the flag is false


def test_without_retries_the_state_flag_says_no_rollback_follows(stair_fmu):
    r = simulate(chain(stair_fmu.path, 1.0), SimulationConfig(stop_time=10 * H, step=H))
    assert r["bad.no_set_prior"][0] == -1 and np.all(r["bad.no_set_prior"][1:] == 1)


def test_a_pythonfmu_discard_asks_to_terminate_and_is_not_retried(faulty_fmu):
    """pythonfmu 0.7.0 sets fmi2Terminated with every Discard: the run ends there, cleanly, with no retry."""
    system = System(components=(Component("bad", faulty_fmu.path, {"mode": 1, "fail_at": 3, "max_step": 3e-4}),),
                    record=("bad.count",))
    r = simulate(system, SimulationConfig(stop_time=10 * H, step=H, discard_retries=3))
    assert list(r["bad.count"]) == [0, 1, 2, 3] and [e["event"] for e in r.events] == ["terminated"]
    assert r.events[0]["component"] == "bad" and r.events[0]["step_start"] == pytest.approx(3 * H)


def test_retries_are_bounded(stair_fmu):
    with pytest.raises(PartialResultError, match=r"still discarded after 2 halvings of the step \(4 substeps\)") \
            as caught:
        simulate(chain(stair_fmu.path, 1e-6), SimulationConfig(stop_time=10 * H, step=H, discard_retries=2))
    assert list(caught.value.result["time"]) == pytest.approx([0.0, H, 2 * H, 3 * H])


def test_without_retries_a_discard_stops_the_run(stair_fmu):
    with pytest.raises(PartialResultError, match="bad: fmi2DoStep returned Discard at t = 0.003 s"):
        simulate(chain(stair_fmu.path, 3e-4), SimulationConfig(stop_time=10 * H, step=H))


def test_retry_needs_every_component_to_save_its_state(stair_fmu, tmp_path):
    stateless = tmp_path / "Stateless.fmu"
    with zipfile.ZipFile(stair_fmu.path) as src, zipfile.ZipFile(stateless, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == "modelDescription.xml":
                data = data.replace(b'canGetAndSetFMUstate="true"', b'canGetAndSetFMUstate="false"')
            dst.writestr(item, data)
    system = System(components=(Component("bad", stair_fmu.path, {"discard_from": 0}), Component("old", stateless)),
                    connections=(Connection("bad.y", "old.u"),))
    with pytest.raises(ConfigurationError, match="component 'old' cannot get and set its FMU state"):
        simulate(system, SimulationConfig(stop_time=10 * H, step=H, discard_retries=2))


def test_cli_retries_discarded_steps_and_records_them(stair_fmu, tmp_path, capsys):
    from cosim.cli import main
    from cosim.formats.results import read_npz
    from cosim.formats.ssp import write_ssp

    system = chain(stair_fmu.path, 3e-4)
    path = write_ssp(System(system.components, system.connections), tmp_path / "chain.ssp", stop_time=10 * H)
    out = tmp_path / "r.npz"
    assert main(["simulate", str(path), "--step", str(H), "--discard-retries", "2", "--out", str(out)]) == 0
    assert "7 discarded steps were retaken in substeps" in capsys.readouterr().out  # steps 3 to 9
    _, meta = read_npz(out)
    assert [e["substeps"] for e in meta["events"]] == [4] * 7
    assert [e["time"] for e in meta["events"]] == pytest.approx([n * H for n in range(3, 10)])
