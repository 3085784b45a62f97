"""A simulation through cosim.master alone (a fresh interpreter, native and pythonfmu FMUs, every loop) loads none
of the layers above the master, and no module of cosim imports a front end's library; importing one of them
makes the check fire (so it is not vacuous).

What others load is not the master's: numba imports yaml (numba.core.config reads an optional
.numba_config.yaml) and, through unittest and, while compiling, scipy, argparse; pythonfmu FMUs run their own
Python code in the process. So the libraries are checked by who imports them (an import hook records each
importer), and, for the Python loop with native FMUs, where nothing else runs, by their absence from sys.modules.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LIBRARIES = ["dask", "distributed", "matplotlib", "yaml", "argparse", "pydantic"]
LAYERS = ["cosim.sweep", "cosim.experiments", "cosim.checks", "cosim.cli", "cosim.formats"]

SCRIPT = """
import builtins, json, sys
controller, plant, loops, preload, forbidden = sys.argv[1], sys.argv[2], sys.argv[3].split(","), sys.argv[4], \\
    json.loads(sys.argv[5])
by_cosim = set()  # forbidden modules some module of cosim imported
plain_import = builtins.__import__


def watched_import(name, globals=None, locals=None, fromlist=(), level=0):
    importer = (globals or {}).get("__name__", "")
    if level == 0 and importer.split(".")[0] == "cosim" and any(name == f or name.startswith(f + ".")
                                                              for f in forbidden):
        by_cosim.add(name)
    return plain_import(name, globals, locals, fromlist, level)


builtins.__import__ = watched_import
for name in filter(None, preload.split(",")):  # the must-fail case imports one on purpose
    __import__(name)
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import Sine
from cosim.master.system import Component, Connection, System

system = System(components=(Component("ctrl", controller, {"k": 81.81, "beta": 0.88}), Component("plant", plant)),
                connections=(Connection("plant.q_meas", "ctrl.q"), Connection("plant.qd_meas", "ctrl.qd"),
                             Connection("ctrl.tau", "plant.tau_cmd")),
                record=("plant.q", "ctrl.tau"), signals={"ctrl.q_des": Sine(0.5, 2.0)})
runs = [simulate(system, SimulationConfig(stop_time=0.05, step=1e-3, loop=loop, progress=False)) for loop in loops]
assert all(run.tobytes() == runs[0].tobytes() for run in runs) and len(runs[0]) == 51
loaded = sorted(m for m in sys.modules if any(m == f or m.startswith(f + ".") for f in forbidden))
print(json.dumps({"loaded": loaded, "imported by cosim": sorted(by_cosim)}))
"""


def after_runs(controller, plant, loops: str, preload: str = "") -> dict:
    """{'loaded': the forbidden modules a fresh interpreter holds after running the closed loop with each of
    `loops` (after importing `preload`), 'imported by cosim': those a module of cosim imported itself}."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(controller), str(plant), loops, preload,
                          json.dumps(LIBRARIES + LAYERS)], capture_output=True, text=True, timeout=300, env=env,
                         cwd=ROOT)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.splitlines()[-1])


def layers(modules: list[str]) -> list[str]:
    return [m for m in modules if m.startswith("cosim.")]


def test_the_python_loop_on_native_fmus_loads_none_of_them(controller_native_fmu, plant_native_fmu):
    assert after_runs(controller_native_fmu.path, plant_native_fmu.path, "python")["loaded"] == []


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_no_module_of_cosim_imports_them_in_any_loop(kind, controller_fmu, plant_fmu, controller_native_fmu,
                                                     plant_native_fmu):
    fmus = (controller_native_fmu, plant_native_fmu) if kind == "native" else (controller_fmu, plant_fmu)
    seen = after_runs(fmus[0].path, fmus[1].path, "python,compiled,auto")
    assert layers(seen["loaded"]) == [] and seen["imported by cosim"] == []


@pytest.mark.parametrize("module", ["yaml", "cosim.formats.yaml_files", "cosim.cli"])
def test_the_checks_fire_when_one_is_loaded(module, controller_native_fmu, plant_native_fmu):
    seen = after_runs(controller_native_fmu.path, plant_native_fmu.path, "python", preload=module)
    assert module in seen["loaded"]
    if module.startswith("cosim."):
        assert layers(seen["loaded"])
    if module == "cosim.formats.yaml_files":  # a module of cosim that imports yaml itself
        assert "yaml" in seen["imported by cosim"]
