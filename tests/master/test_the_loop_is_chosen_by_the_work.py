"""loop='auto' takes the compiled loop only where it pays for numba's start-up (cosim.master.compiled_loop.pays_off):
a run's component-steps x PYTHON_STEP_S, plus what the Python loop already cost the process and the work announced
with expect_work (a sweep's batch announces its runs), against NUMBA_START_S; always once numba is loaded. The bounds are the
closed form NUMBA_START_S / PYTHON_STEP_S component-steps; results do not depend on the choice (both loops are equal
bit for bit: test_compiled_loop_equals_python_loop)."""
from __future__ import annotations

import sys

import pytest

from cosim.master import compiled_loop
from cosim.master.compiled_loop import NUMBA_START_S, PYTHON_STEP_S, expect_work, pays_off

BREAK_EVEN = round(NUMBA_START_S / PYTHON_STEP_S)  # component-steps


@pytest.fixture
def fresh_process(monkeypatch):
    """As in a process that has not loaded numba or a sweep, and has run nothing yet."""
    monkeypatch.delitem(sys.modules, "numba", raising=False)
    monkeypatch.setattr(compiled_loop, "_PROCESS", {"python_s": 0.0, "expected_s": 0.0})


def test_a_short_run_takes_the_python_loop_and_a_long_one_the_compiled(fresh_process):
    assert pays_off(2000) != ""  # 1 s of a two-component loop at 1 ms
    assert "numba's start-up" in pays_off(BREAK_EVEN - 1)
    assert pays_off(BREAK_EVEN) == ""
    assert pays_off(10 * BREAK_EVEN) == ""


def test_repeated_short_runs_switch_once_they_paid_the_start_up(fresh_process, monkeypatch):
    class Coupling:  # what choose reads of a coupling that the compiled loop can run
        slaves = [object(), object()]

    built = []
    monkeypatch.setattr(compiled_loop, "unsupported", lambda *args: "")
    monkeypatch.setattr(compiled_loop, "_kernel", lambda: None)  # numba stays as the fixture left it
    monkeypatch.setattr(compiled_loop, "CompiledLoop", lambda *args: built.append(args) or "compiled")
    runs = [compiled_loop.choose("auto", Coupling(), None, None, None, 1, None, 1000) for _ in range(200)]
    first = runs.index("compiled")
    assert first == BREAK_EVEN // 2000 - 1  # the run that brings the Python loop's cost to the start-up
    assert set(runs[:first]) == {None} and set(runs[first:]) == {"compiled"}
    assert compiled_loop.choose("python", Coupling(), None, None, None, 1, None, 10 ** 9) is None
    assert compiled_loop.choose("compiled", Coupling(), None, None, None, 1, None, 1) == "compiled"


def test_a_broken_numba_falls_back_to_the_python_loop_unless_compiled_was_asked_for(fresh_process, monkeypatch):
    class Coupling:
        slaves = [object()]

    def broken():
        raise ImportError("numba 0.0 needs numpy < 1.0")

    monkeypatch.setattr(compiled_loop, "unsupported", lambda *args: "")
    monkeypatch.setattr(compiled_loop, "_kernel", broken)
    assert compiled_loop.choose("auto", Coupling(), None, None, None, 1, None, 10 * BREAK_EVEN) is None
    with pytest.raises(ValueError, match="numba, which cannot be imported: numba 0.0 needs numpy"):
        compiled_loop.choose("compiled", Coupling(), None, None, None, 1, None, 1)


def test_announced_work_takes_the_compiled_loop_from_the_first_run(fresh_process):
    assert pays_off(2000) != ""
    expect_work(600 * 2000)  # a sweep of 600 runs of 2000 component-steps
    assert pays_off(2000) == ""


def test_numba_loaded_always_takes_it(fresh_process, monkeypatch):
    assert pays_off(1) != ""
    monkeypatch.setitem(sys.modules, "numba", type(sys)("numba"))
    assert pays_off(1) == ""


def test_a_sweep_batch_announces_its_runs(fresh_process, monkeypatch):
    from cosim.sweep import runner

    class Plan:  # what run_batch reads before its runs
        stop_time, step = 1.0, 0.001
        system = type("System", (), {"components": (0, 1)})()

    monkeypatch.setattr(runner, "prepared_enabled", lambda: False)
    monkeypatch.setattr(runner, "run_one", lambda *args: {"status": "ok", "error": ""})
    assert pays_off(2000) != ""
    runner.run_batch(Plan(), {}, 0, {"plant.J": [0.1] * 300})  # 300 runs of 2000 component-steps
    assert pays_off(2000) == ""
