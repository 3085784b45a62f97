"""Repeated runs in one process leave nothing behind: healthy pythonfmu instances are reset and reused
(cosim.platform.instance_pool) instead of instantiated again (pythonfmu 0.7.0's fmi2Instantiate leaks a new copy of the slave
class and a sys.path entry per instance). Reused instances give the same results bit for bit as fresh ones, also
after a run that changed parameters; failed instances are never reused; pooled instances are freed at exit."""
import gc
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from cosim.platform import instance_pool
from cosim.master.observers import Observer
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.master.fmi.fmi2_cs import FmuSlave
from cosim.master.system import Component, System
from tests.support.plain_fmus import build_plain_fmu
from tests.platform.test_foreign_fmus_fail_safely import RAISING_PLANT

RAMP = '''
import os

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {cls}(Fmi2Slave):
    """y' = gain (explicit Euler, exact for a constant rate): y(t_n) = gain * t_n; gain is a parameter (default 2).
    With PLAIN_RAMP_LOG set, every object's creation and deletion is appended to that file."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.gain, self.y = 2.0, 0.0
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self._say("init")

    def _say(self, what):
        if os.environ.get("PLAIN_RAMP_LOG"):
            with open(os.environ["PLAIN_RAMP_LOG"], "a") as log:
                log.write(what + "\\n")

    def __del__(self):
        self._say("del")

    def do_step(self, current_time, step_size):
        self.y += self.gain * step_size
        return True
'''

T1_CTRL = {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0, "q_des": 1.0}
NOISY_PLANT = {"J": 0.187, "enc_res": 4.79e-5, "noise_std": 2e-5, "seed": 1}  # hidden state: the noise generator
SHORT = SimulationConfig(stop_time=0.1, step=1e-3, progress=False)


@pytest.fixture(scope="module")
def ramp_fmu(tmp_path_factory):
    return build_plain_fmu(tmp_path_factory.mktemp("ramp"), "plain_ramp_pool", RAMP.format(cls="PlainRampPool"))


@pytest.fixture(autouse=True)
def empty_pool():
    instance_pool.free_pooled_instances()
    yield
    instance_pool.free_pooled_instances()


def ramp_system(fmu, gain=None):
    return System(components=(Component("ramp", fmu, {} if gain is None else {"gain": gain}),), record=("ramp.y",))


def classes_named(*names) -> int:
    gc.collect()
    return sum(1 for o in gc.get_objects() if isinstance(o, type) and o.__name__ in names)


def test_reused_instances_give_the_results_of_fresh_ones_bit_for_bit(controller_fmu, plant_fmu):
    """T.1's PHD loop with a noisy encoder: fresh instances; then a run with other parameters (law, gains, inertia,
    noise seed), whose instances are reset and taken by the next run with T.1's: the same table, byte for byte."""
    t1 = standard_closed_loop(controller_fmu.path, plant_fmu.path, T1_CTRL, NOISY_PLANT)
    other = standard_closed_loop(controller_fmu.path, plant_fmu.path,
                                 {"law": 2, "k": 30.0, "b": 1.83, "q_des": -0.5, "wc": 40.0},
                                 {"J": 1.0, "enc_res": 1e-3, "noise_std": 1e-3, "seed": 7, "q0": 0.3})
    config = SimulationConfig(stop_time=0.5, step=1e-3, progress=False)
    fresh = simulate(t1, SimulationConfig(stop_time=0.5, step=1e-3, progress=False, reuse_instances=False))
    assert instance_pool.pooled_count() == 0
    changed = simulate(other, config)
    assert sorted(instance_pool.pooled_names()) == ["ctrl", "plant"]
    assert not np.array_equal(changed["plant.q"], fresh["plant.q"])
    taken = []
    reused = simulate(t1, config, observers=[Observer(1, lambda n, t: taken.append(instance_pool.pooled_count()))])
    assert taken[0] == 0  # both instances came from the pool
    assert reused.dtype == fresh.dtype and reused.tobytes() == fresh.tobytes()
    assert sorted(instance_pool.pooled_names()) == ["ctrl", "plant"]


def test_reset_restores_parameter_defaults_and_a_skipped_reset_would_not(ramp_fmu, monkeypatch):
    """A plain pythonfmu ramp (y = gain * t, default gain 2): after a run with gain = 5 the reused instance starts
    again from y = 0 with gain 2. The same sequence with fmi2Reset skipped continues the old run: the check fails."""
    steps = np.arange(101) * 1e-3
    simulate(ramp_system(ramp_fmu, gain=5.0), SHORT)
    again = simulate(ramp_system(ramp_fmu), SHORT)
    np.testing.assert_allclose(again["ramp.y"], 2.0 * steps, rtol=0, atol=1e-12)

    instance_pool.free_pooled_instances()
    monkeypatch.setattr(FmuSlave, "_reset", lambda self: True)  # what reuse without fmi2Reset would give
    simulate(ramp_system(ramp_fmu, gain=5.0), SHORT)
    stale = simulate(ramp_system(ramp_fmu), SHORT)
    assert abs(stale["ramp.y"][-1] - 0.2) > 0.1  # gain 5 kept and y continued from 0.5


def test_a_foreign_pythonfmu_fmu_runs_200_times_without_growth(ramp_fmu):
    """200 runs of a plain `pythonfmu build` FMU in one process: no new copy of its class (a fresh pythonfmu 0.7.0
    instance leaks one), no sys.path entry, fewer new Python objects than runs; every run equals y = 2 t."""
    steps = np.arange(101) * 1e-3
    simulate(ramp_system(ramp_fmu), SHORT)
    classes, path = classes_named("PlainRampPool"), len(sys.path)
    objects = len(gc.get_objects())
    for _ in range(200):
        result = simulate(ramp_system(ramp_fmu), SHORT)
        np.testing.assert_allclose(result["ramp.y"], 2.0 * steps, rtol=0, atol=1e-12)
    assert classes_named("PlainRampPool") == classes
    assert len(sys.path) == path
    assert len(gc.get_objects()) - objects < 200


def test_the_standard_loop_leaves_no_class_or_object_behind_per_run(controller_fmu, plant_fmu):
    """50 runs of the standard loop (pythonfmu controller and plant): no new slave classes (without reuse, two per
    run), no sys.path entries, fewer than 2 new Python objects per run (without reuse, about 100 per run)."""
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, T1_CTRL, NOISY_PLANT)
    simulate(system, SHORT)
    classes, path = classes_named("PHDController", "ArmPlant"), len(sys.path)
    objects = len(gc.get_objects())
    for _ in range(50):
        simulate(system, SHORT)
    assert classes_named("PHDController", "ArmPlant") == classes
    assert len(sys.path) == path
    assert len(gc.get_objects()) - objects < 100


def test_without_reuse_a_foreign_fmu_leaks_its_class_per_run_and_sys_path_stays_put(ramp_fmu, monkeypatch):
    """reuse_instances=False and PHD_COSIM_REUSE_INSTANCES=0 free every instance (nothing pooled); then pythonfmu's
    class copy per instance shows (the checks above are not vacuous); sys.path still gets one entry per FMU."""
    off = SimulationConfig(stop_time=0.01, step=1e-3, progress=False, reuse_instances=False)
    simulate(ramp_system(ramp_fmu), off)
    classes, path = classes_named("PlainRampPool"), len(sys.path)
    for _ in range(3):
        simulate(ramp_system(ramp_fmu), off)
    assert instance_pool.pooled_count() == 0
    assert classes_named("PlainRampPool") == classes + 3
    monkeypatch.setenv(instance_pool.ENV, "0")
    simulate(ramp_system(ramp_fmu), SHORT)
    assert instance_pool.pooled_count() == 0
    assert classes_named("PlainRampPool") == classes + 4
    assert len(sys.path) == path


def test_fresh_instances_of_this_projects_fmus_leak_no_class(controller_fmu, plant_fmu):
    """This project's FMUs bundle their slave under a thin entry module (cosim.fmus.build.thin_entry_module): 20 runs
    with fresh instances create no class copy, add no sys.path entry, and keep the entry modules' globals at a
    constant reference count (pythonfmu 0.7.0 releases one reference per instance, which the module gives back)."""
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, T1_CTRL, NOISY_PLANT)
    off = SimulationConfig(stop_time=0.01, step=1e-3, progress=False, reuse_instances=False)
    simulate(system, off)
    entries = [sys.modules[name].__dict__ for name in ("phd_controller", "arm_plant")]
    gc.collect()
    classes, path, references = classes_named("PHDController", "ArmPlant"), len(sys.path), \
        [sys.getrefcount(d) for d in entries]
    for _ in range(20):
        simulate(system, off)
    gc.collect()
    assert classes_named("PHDController", "ArmPlant") == classes
    assert len(sys.path) == path
    assert [sys.getrefcount(d) for d in entries] == references


def test_bad_reuse_settings_are_one_line_errors(controller_fmu, plant_fmu, monkeypatch):
    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, T1_CTRL, NOISY_PLANT)
    with pytest.raises(ValueError, match=r"^reuse_instances = 'yes' is not allowed; it must be True or False$"):
        simulate(system, SimulationConfig(stop_time=0.1, step=1e-3, reuse_instances="yes"))
    monkeypatch.setenv(instance_pool.ENV, "flase")
    with pytest.raises(ValueError, match=r"^environment variable PHD_COSIM_REUSE_INSTANCES = 'flase' is not "
                                         r"allowed; use 1 or 0"):
        simulate(system, SHORT)
    assert instance_pool.pooled_count() == 0


def test_an_instance_that_failed_is_never_reused(tmp_path_factory, controller_fmu):
    """A plain plant that raises at t = 0.1 s: it is left alone (not reset, not pooled, not freed); the controller,
    healthy, is reused by the next run, which fails the same way with a fresh plant."""
    plant = build_plain_fmu(tmp_path_factory.mktemp("raising_pool"), "plain_raising_plant_pool", RAISING_PLANT)
    system = standard_closed_loop(controller_fmu.path, plant, {"law": 2, "k": 30.0, "b": 1.83, "q_des": 1.0},
                                  record=("plant.q",))
    config = SimulationConfig(stop_time=0.5, step=1e-3, progress=False)
    for _ in range(3):
        with pytest.raises(PartialResultError, match="plain plant gave up at t = 0.100 s") as failed:
            simulate(system, config)
        assert len(failed.value.result) == 101
        assert instance_pool.pooled_names() == ["ctrl"]


def test_a_reused_instance_reports_its_messages_to_the_run_that_uses_it(controller_fmu, plant_fmu):
    """A healthy run pools ctrl; the next run takes it with k = -1, which the controller refuses: the error carries
    the controller's own message (its log callback now feeds this run), and the refused instance is not pooled."""
    simulate(standard_closed_loop(controller_fmu.path, plant_fmu.path, T1_CTRL, NOISY_PLANT), SHORT)
    assert sorted(instance_pool.pooled_names()) == ["ctrl", "plant"]
    bad = standard_closed_loop(controller_fmu.path, plant_fmu.path, {**T1_CTRL, "k": -1.0}, NOISY_PLANT)
    with pytest.raises(PartialResultError, match=r"ctrl: .*k = -1\.0 is negative; it must be >= 0"):
        simulate(bad, SHORT)
    assert instance_pool.pooled_names() == ["plant"]


def test_the_pool_is_bounded_and_frees_the_oldest():
    freed = []

    class Instance:
        def __init__(self, n):
            self.n = n

        def freeInstance(self):
            freed.append(self.n)

    for n in range(instance_pool.MAX_PER_KEY + 2):
        instance_pool.give(("a.fmu", "guid", "A", "a"), Instance(n))
    assert freed == [0, 1] and instance_pool.pooled_count() == instance_pool.MAX_PER_KEY
    for n in range(100, 100 + instance_pool.MAX_TOTAL):
        instance_pool.give(("b.fmu", "guid", "B", f"b{n}"), Instance(n))
    assert instance_pool.pooled_count() == instance_pool.MAX_TOTAL
    assert freed == list(range(instance_pool.MAX_PER_KEY + 2))  # the first key's, oldest first
    assert instance_pool.free_pooled_instances() == instance_pool.MAX_TOTAL and instance_pool.pooled_count() == 0


EXIT_SCRIPT = """
import atexit, gc, sys
atexit.register(gc.collect)  # runs last: the slave objects the freed instances released are collected
from cosim.platform import instance_pool
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.system import Component, System
if sys.argv[2] == "without-exit-hook":
    atexit.unregister(instance_pool.free_pooled_instances)
system = System(components=(Component("ramp", sys.argv[1]),), record=("ramp.y",))
for _ in range(5):
    simulate(system, SimulationConfig(stop_time=0.01, step=1e-3, progress=False))
assert instance_pool.pooled_count() == 1
"""


@pytest.mark.parametrize("hook", ["with-exit-hook", "without-exit-hook"])
def test_pooled_instances_are_freed_at_interpreter_exit(ramp_fmu, tmp_path, hook):
    """Every slave object the pooled instance created is released by the time the process ends (5 runs: 6 objects,
    one per fmi2Instantiate or fmi2Reset); without the exit hook the last one would stay."""
    log = tmp_path / "ramp.log"
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(EXIT_SCRIPT), str(ramp_fmu), hook],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env={**os.environ, "PLAIN_RAMP_LOG": str(log),
                               "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])})
    assert done.returncode == 0, done.stderr
    lines = log.read_text().split()
    assert lines.count("init") == 6
    assert lines.count("del") == (6 if hook == "with-exit-hook" else 5)
