"""The compiled coupling loop (cosim.master.compiled_loop) gives the Python loop's results bit for bit: both algorithms,
native FMUs, multi-rate components, signals, connections with gain and offset through a third C FMU,
record_every, observers between chunks; the same error, with the same rows kept, when an output turns NaN or an
FMU fails a step; the same FMI calls in the same order; pythonfmu FMUs too; and what it does not do (discard
retries) runs in the Python loop."""
from __future__ import annotations

import ctypes

import numpy as np
import pytest

from cosim.master.compiled_loop import CompiledLoop, choose
from cosim.master.observers import Observer
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.master.signals import Chirp, Sine, Step
from cosim.master.system import Component, Connection, System

LINKS = (Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
         Connection("ctrl.tau", "plant.tau_cmd"))
CTRL = {"k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0, "tau_max": 5.0}
PLANT = {"mgl": 0.8, "enc_res": 1e-4, "noise_std": 2e-5, "seed": 4}


def loop_system(ctrl_fmu, plant_fmu, ctrl_multiple=1, extra=()) -> System:
    return System(components=(Component("ctrl", ctrl_fmu.path, CTRL, step_multiple=ctrl_multiple),
                              Component("plant", plant_fmu.path, PLANT), *extra),
                  connections=LINKS, record=("plant.q", "plant.qd_meas", "ctrl.tau"),
                  signals={"ctrl.q_des": Chirp(0.5, 1.0, 40.0, 1.5, start_time=0.1),
                           "plant.tau_dist": Sine(0.2, 7.0, offset=-0.05)})


def both_loops(system: System, **config) -> tuple[np.ndarray, np.ndarray]:
    runs = [simulate(system, SimulationConfig(progress=False, loop=loop, **config)) for loop in ("python", "compiled")]
    assert runs[0].dtype == runs[1].dtype and len(runs[0]) > 10
    return runs[0], runs[1]


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-exchange-after-step"])
@pytest.mark.parametrize("ctrl_multiple,every", [(1, 1), (2, 3)], ids=["single_rate", "multi_rate_every_3"])
def test_closed_loop_results_are_identical(controller_native_fmu, plant_native_fmu, algorithm, ctrl_multiple,
                                           every):
    python, compiled = both_loops(loop_system(controller_native_fmu, plant_native_fmu, ctrl_multiple),
                                  stop_time=1.8, step=1e-3, algorithm=algorithm, record_every=every)
    assert np.ptp(python["plant.q"]) > 0.1  # the loop did something
    assert python.tobytes() == compiled.tobytes()


def amplified_system(ctrl_fmu, plant_fmu, status_fmu, fail_at: int = 10**6) -> System:
    """StatusFmu (C, y = u) between controller and plant, on connections with gain and offset."""
    return System(components=(Component("ctrl", ctrl_fmu.path, CTRL),
                              Component("amp", status_fmu.path, {"fail_at": fail_at}),
                              Component("plant", plant_fmu.path, PLANT)),
                  connections=(Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
                               Connection("ctrl.tau", "amp.u", gain=0.5, offset=0.01),
                               Connection("amp.y", "plant.tau_cmd", gain=1.0, offset=-0.02)),
                  record=("plant.q", "amp.y"), signals={"ctrl.q_des": Step(0.05, 1.0)})


def test_three_components_with_gain_and_offset_are_identical(controller_native_fmu, plant_native_fmu, status_fmu):
    system = amplified_system(controller_native_fmu, plant_native_fmu, status_fmu)
    for algorithm in ("gauss-seidel", "jacobi", "jacobi-exchange-after-step"):
        python, compiled = both_loops(system, stop_time=1.0, step=1e-3, algorithm=algorithm)
        assert python.tobytes() == compiled.tobytes(), algorithm


def test_observers_see_the_same_calls(controller_native_fmu, plant_native_fmu):
    system = loop_system(controller_native_fmu, plant_native_fmu)
    calls = {}
    for loop in ("python", "compiled"):
        seen = []
        simulate(system, SimulationConfig(stop_time=3.0, step=1e-3, progress=False, loop=loop),
                 observers=[Observer(700, lambda n, t: seen.append((n, t))), Observer(1024, lambda n, t: seen.append(
                     ("b", n, t)))])
        calls[loop] = seen
    assert calls["compiled"] == calls["python"] and len(calls["python"]) == 4 + 2


def test_nan_output_gives_the_same_error_and_rows(controller_native_fmu, plant_native_fmu):
    """A signal drives the plant's disturbance to a huge torque: the arm's state overflows to NaN."""
    system = System(components=(Component("ctrl", controller_native_fmu.path, CTRL),
                                Component("plant", plant_native_fmu.path, {"sea_wn": 0.0, "J": 1e-300})),
                    connections=LINKS, record=("plant.q",), signals={"plant.tau_dist": Step(0.2, 1e300)})
    errors = {}
    for loop in ("python", "compiled"):
        with pytest.raises(PartialResultError) as caught:
            simulate(system, SimulationConfig(stop_time=1.0, step=1e-3, progress=False, loop=loop))
        errors[loop] = caught.value
    assert str(errors["python"]) == "plant.q_meas is NaN at t = 0.201 s"
    assert str(errors["compiled"]) == str(errors["python"])
    assert len(errors["python"].result) == 201
    assert errors["compiled"].result.tobytes() == errors["python"].result.tobytes()


def test_a_failed_step_gives_the_same_error_and_rows(controller_native_fmu, plant_native_fmu, status_fmu):
    system = amplified_system(controller_native_fmu, plant_native_fmu, status_fmu, fail_at=300)
    errors = {}
    for loop in ("python", "compiled"):
        with pytest.raises(PartialResultError) as caught:
            simulate(system, SimulationConfig(stop_time=1.0, step=1e-3, progress=False, loop=loop))
        errors[loop] = caught.value
    assert str(errors["python"]).startswith("amp: fmi2DoStep returned Error at t = ")
    assert str(errors["compiled"]) == str(errors["python"])
    assert errors["compiled"].result.tobytes() == errors["python"].result.tobytes()


def test_what_the_compiled_loop_cannot_do_runs_in_python(controller_native_fmu, plant_native_fmu):
    from cosim.master.algorithms import GaussSeidel
    from cosim.master.coupling import Coupling  # noqa: F401 - the planner reads a Coupling's fields

    system = loop_system(controller_native_fmu, plant_native_fmu)
    result = simulate(system, SimulationConfig(stop_time=0.5, step=1e-3, progress=False, discard_retries=2,
                                               loop="compiled"))
    assert result.tobytes() == simulate(system, SimulationConfig(stop_time=0.5, step=1e-3, progress=False,
                                                                 loop="python")).tobytes()

    class Fake:
        discrete, record_slots, slaves = [[]], [(0, 0)], []

    assert choose("compiled", Fake(), GaussSeidel(order=[0]), None, None, 1, None) is None
    assert choose("python", Fake(), GaussSeidel(), None, None, 1, None) is None
    with pytest.raises(ValueError, match="loop = 'fast' is not known"):
        SimulationConfig(stop_time=1.0, step=0.1, loop="fast").steps()
    assert CompiledLoop  # the class the auto mode builds


def test_auto_uses_the_compiled_loop(controller_native_fmu, plant_native_fmu, monkeypatch):
    """Guards against a vacuous comparison: 'compiled' and 'auto' really run the kernel ('auto' on this short run
    because numba is loaded in this process: compiled_loop.pays_off; test_the_loop_is_chosen_by_the_work)."""
    import cosim.master.compiled_kernel  # noqa: F401 - numba loaded, whatever ran before
    import cosim.master.compiled_loop as compiled_loop

    calls = []
    real = compiled_loop.CompiledLoop.run
    monkeypatch.setattr(compiled_loop.CompiledLoop, "run", lambda self, *a, **k: (calls.append(1), real(self, *a,
                                                                                                          **k)))
    system = loop_system(controller_native_fmu, plant_native_fmu)
    simulate(system, SimulationConfig(stop_time=0.1, step=1e-3, progress=False))
    simulate(system, SimulationConfig(stop_time=0.1, step=1e-3, progress=False, loop="python"))
    assert calls == [1]


GET_SET = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                           ctypes.POINTER(ctypes.c_double))
DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)


def count_fmi_calls(monkeypatch) -> list:
    """Every fmi2GetReal / fmi2SetReal / fmi2DoStep any FmuSlave makes from now on, as (function, instance,
    number of values or step size), through C callbacks put in place of the binaries' function pointers: the
    Python loop calls them through ctypes, the compiled loop through their addresses."""
    import cosim.master.fmi.fmi2_cs as slave_module

    calls: list = []
    real_init = slave_module.FmuSlave.__init__

    def counting_init(self, name, fmu_path, *args, **kwargs):
        real_init(self, name, fmu_path, *args, **kwargs)
        get, put, step = self.raw_get_real, self.raw_set_real, self._raw_do_step
        self._counting = (GET_SET(lambda c, vr, n, v: calls.append(("get", name, n)) or get(c, vr, n, v)),
                          GET_SET(lambda c, vr, n, v: calls.append(("set", name, n)) or put(c, vr, n, v)),
                          DO_STEP(lambda c, t, h, flag: calls.append(("step", name, h)) or step(c, t, h, flag)))
        self.raw_get_real, self.raw_set_real, self._raw_do_step = self._counting

    monkeypatch.setattr(slave_module.FmuSlave, "__init__", counting_init)
    return calls


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi", "jacobi-exchange-after-step"])
def test_both_loops_make_the_same_fmi_calls(controller_native_fmu, plant_native_fmu, algorithm, monkeypatch):
    calls = count_fmi_calls(monkeypatch)
    made = {}
    for loop in ("python", "compiled"):
        calls.clear()
        simulate(loop_system(controller_native_fmu, plant_native_fmu, ctrl_multiple=2),
                 SimulationConfig(stop_time=0.3, step=1e-3, progress=False, loop=loop, algorithm=algorithm,
                                  record_every=3))
        made[loop] = list(calls)
    assert len(made["python"]) > 4 * 300 and made["compiled"] == made["python"]


def test_the_benchmark_loop_makes_six_fmi_calls_per_step(controller_native_fmu, plant_native_fmu, monkeypatch):
    """The sequence benchmarks/bench_master_overhead.py's floor repeats: nothing read or set twice."""
    from cosim.fmus.standard_loop import standard_closed_loop

    calls = count_fmi_calls(monkeypatch)
    for loop in ("python", "compiled"):
        calls.clear()
        simulate(standard_closed_loop(controller_native_fmu.path, plant_native_fmu.path),
                 SimulationConfig(stop_time=0.1, step=1e-3, progress=False, loop=loop))
        steady = calls[-6 * 50:]
        assert steady == [("set", "ctrl", 2), ("step", "ctrl", 1e-3), ("get", "ctrl", 1), ("set", "plant", 1),
                          ("step", "plant", 1e-3), ("get", "plant", 5)] * 50, loop
        assert len(calls) == 6 * 100 + 5  # and before the steps: initialization and the first record


def test_pythonfmu_fmus_run_in_the_compiled_loop(controller_fmu, plant_fmu, monkeypatch):
    """By default, with identical results (the exit-time fix that makes this safe: test_pythonfmu_processes_exit)."""
    import cosim.master.compiled_loop as compiled_loop

    runs = []
    real = compiled_loop.CompiledLoop.run
    monkeypatch.setattr(compiled_loop.CompiledLoop, "run", lambda self, *a, **k: (runs.append(1), real(self, *a, **k)))
    python, compiled = both_loops(loop_system(controller_fmu, plant_fmu), stop_time=0.3, step=1e-3)
    assert runs == [1] and python.tobytes() == compiled.tobytes()


@pytest.mark.parametrize("start,step", [(0.0, 1e-3), (0.3, 0.1), (-2.5, 1 / 3), (1e6, 7e-5), (0.0, 2.0 ** -20)])
def test_vectorized_grid_times_equal_the_time_grid(start, step):
    from cosim.master.compiled_loop import grid_times
    from cosim.master.time_grid import TimeGrid

    grid = TimeGrid(start, step)
    expected = np.array([grid(n) for n in range(12_340, 25_001)])
    assert grid_times(grid, 12_340, 25_000).tobytes() == expected.tobytes()
