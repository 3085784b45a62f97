"""A serial sweep through prepared systems (instances reset and reused, coupling and compiled loop kept:
cosim.master.prepared_run) writes the results of fresh simulate() runs (PHD_COSIM_PREPARED_RUNS=0, the old path) bit
for bit, on T.4's loop with native and pythonfmu FMUs: runs with other controllers, inertias, step times (one at
t = 0, where the step is a start value) and a failing run (J = 0: the plant refuses it leaving initialization) in
between, and a controller preset that leaves nu at the FMU's start value after one that set it. The comparison is
not vacuous: reusing the instances without fmi2Reset changes the table (that run keeps the previous nu)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.master.fmi.fmi2_cs import FmuSlave
from cosim.platform import instance_pool
from cosim.sweep import runner
from cosim.sweep.engine import run_sweep
from cosim.sweep.store import read_results

CONTROLLERS = {"PHD": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.3},
               "PD": {"law": 2, "k": 30.0, "b": 1.83},
               "PHD-default-nu": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05}}  # nu: the FMU's start value


def spec(fmus: str) -> dict:
    return {"name": "prepared", "kind": "sweep", "system": "standard_loop", "source": "test", "fmus": fmus,
            "controllers": CONTROLLERS,
            "start_values": {"ctrl": {"wc": 120.0}, "plant": {"noise_std": 2e-5, "seed": 1, "enc_res": 4.79e-5}},
            "simulation": {"stop_time": 0.2, "step": 0.001},
            "parameters": {"zip": {"controller": ["PHD", "PD", "PHD", "PD", "PHD", "PHD-default-nu", "PD",
                                                  "PHD-default-nu"],
                                   "plant.J": [0.187, 0.5, 0.0, 0.187, 0.187, 1.5, 0.3, 0.187],
                                   "step.time": [0.0, 0.05, 0.05, 0.0, 0.02, 0.0, 0.05, 0.0]}},
            "metrics": ["stable", "overshoot_pct", "max_abs_torque", "energy_J", "final_error"],
            "expressions": {"q_end": "final(plant.q)"}}


def table(tmp_path, fmus, label, monkeypatch, prepared: str) -> dict:
    monkeypatch.setenv(runner.PREPARED_ENV, prepared)
    run_sweep(spec(fmus["kind"]), tmp_path / label, serial=True, progress=False, fmus=fmus["files"])
    return read_results(tmp_path / label)


def same(a: dict, b: dict) -> bool:
    columns = [name for name in a if name != "wall_time_s"]
    assert columns == [name for name in b if name != "wall_time_s"]
    for name in columns:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        if x.dtype.kind == "f":
            if x.tobytes() != y.tobytes():
                return False
        elif x.tolist() != y.tolist():
            return False
    return True


@pytest.fixture(autouse=True)
def nothing_held_after():
    """Prepared systems and pooled instances are the process's: a test that skipped the reset must not hand its
    stale instances to later tests (seen: the next tests' two loops then differed)."""
    yield
    runner.close_prepared()
    instance_pool.free_pooled_instances()


@pytest.fixture(params=["native", "python"])
def fmus(request):
    names = {"native": ("controller_native_fmu", "plant_native_fmu"), "python": ("controller_fmu", "plant_fmu")}
    controller, plant = (request.getfixturevalue(name) for name in names[request.param])
    return {"kind": request.param, "files": {"controller": controller.path, "plant": plant.path}}


def test_prepared_sweeps_write_the_tables_of_fresh_runs(tmp_path, fmus, monkeypatch):
    instance_pool.free_pooled_instances()
    fresh = table(tmp_path, fmus, "fresh", monkeypatch, "0")
    assert fresh["status"].tolist() == ["ok", "ok", "failed", "ok", "ok", "ok", "ok", "ok"]
    assert "fmi2ExitInitializationMode returned" in fresh["error"][2]  # Error (C), Fatal (pythonfmu)
    assert math.isnan(fresh["energy_J"][2])
    prepared = table(tmp_path, fmus, "prepared", monkeypatch, "1")
    assert same(prepared, fresh)
    again = table(tmp_path, fmus, "again", monkeypatch, "1")  # the instances held since the last sweep
    assert same(again, fresh)


def test_reuse_without_reset_shows_in_the_table(tmp_path, fmus, monkeypatch):
    fresh = table(tmp_path, fmus, "fresh", monkeypatch, "0")
    monkeypatch.setattr(FmuSlave, "_reset", lambda self: True)
    stale = table(tmp_path, fmus, "stale", monkeypatch, "1")
    assert not same(stale, fresh)
