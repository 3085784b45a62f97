"""A C FMU's binary is loaded (dlopen) once per process for all its instances, reference-counted, and unloaded at
exit; an FMU that says canBeInstantiatedOnlyOncePerProcess is loaded per instance as fmpy does."""
from __future__ import annotations

import ctypes
import subprocess
import sys
import textwrap

import pytest

from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.fmi.files import open_fmu
from cosim.master.observers import Observer
from cosim.master.system import Component, System
from cosim.platform import fmpy_fast_load, instance_pool

FRESH = SimulationConfig(stop_time=0.05, step=1e-3, progress=False, reuse_instances=False)
CTRL = {"law": 2, "k": 30.0, "b": 1.83, "q_des": 1.0}


@pytest.fixture
def loads(monkeypatch) -> list[str]:
    """The paths ctypes loads libraries from, from now on."""
    seen: list[str] = []
    original = ctypes.cdll.LoadLibrary

    def counting(path, *args, **kwargs):
        seen.append(str(path))
        return original(path, *args, **kwargs)

    monkeypatch.setattr(ctypes.cdll, "LoadLibrary", counting)
    return seen


def binary(fmu) -> str:
    md, folder = open_fmu("x", fmu.path)
    return fmpy_fast_load.library_path(folder, md.coSimulation.modelIdentifier)


def test_fresh_instances_share_one_loaded_binary(controller_native_fmu, plant_native_fmu, loads):
    instance_pool.free_pooled_instances()
    system = standard_closed_loop(controller_native_fmu.path, plant_native_fmu.path, CTRL)
    first = simulate(system, FRESH)
    for _ in range(10):
        assert simulate(system, FRESH).tobytes() == first.tobytes()
    assert len(loads) <= 2  # at most the first run's two binaries, none again
    libraries = fmpy_fast_load.loaded_libraries()
    assert libraries[binary(controller_native_fmu)] == 0 and libraries[binary(plant_native_fmu)] == 0


def test_two_instances_of_one_binary_count_as_two_users(plant_native_fmu, loads):
    system = System(components=(Component("a", plant_native_fmu.path, {"qd0": 1.0}),
                                Component("b", plant_native_fmu.path, {"qd0": -1.0})),
                    record=("a.q", "b.q"))
    users = []
    result = simulate(system, FRESH, observers=[
        Observer(10, lambda n, t: users.append(fmpy_fast_load.loaded_libraries()[binary(plant_native_fmu)]))])
    assert users and set(users) == {2}
    assert fmpy_fast_load.loaded_libraries()[binary(plant_native_fmu)] == 0
    assert result["a.q"][-1] > 0 > result["b.q"][-1]  # two independent instances of one loaded library
    assert result["a.q"][-1] == -result["b.q"][-1]


def test_an_fmu_instantiable_once_per_process_is_loaded_per_instance(stair_fmu, loads, monkeypatch):
    md, _ = open_fmu("stair", stair_fmu.path)
    monkeypatch.setattr(md.coSimulation, "canBeInstantiatedOnlyOncePerProcess", True)
    system = System(components=(Component("stair", stair_fmu.path, {"u": 1.0}),), record=("stair.counter",))
    for _ in range(3):
        simulate(system, FRESH)
    assert loads.count(binary(stair_fmu)) == 3
    assert fmpy_fast_load.loaded_libraries().get(binary(stair_fmu), 0) == 0  # (an earlier test may have shared it)


def test_a_process_with_shared_binaries_exits_cleanly(controller_native_fmu, plant_native_fmu):
    code = textwrap.dedent(f"""
        from cosim.fmus.standard_loop import standard_closed_loop
        from cosim.master.execution import SimulationConfig, simulate
        system = standard_closed_loop({str(controller_native_fmu.path)!r}, {str(plant_native_fmu.path)!r},
                                      {CTRL!r})
        for reuse in (False, False, True, True):
            simulate(system, SimulationConfig(stop_time=0.05, step=1e-3, progress=False, reuse_instances=reuse))
        print("done")
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert (done.returncode, done.stdout, done.stderr) == (0, "done\n", "")
