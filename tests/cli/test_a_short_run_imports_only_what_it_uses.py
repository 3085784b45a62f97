"""`phd-cosim simulate X.fmu` for 1 s (1000 steps) imports none of the heavy libraries a short run does not use:
numba (and scipy, which numba imports), matplotlib, dask, distributed, pydantic, yaml, tqdm (no progress bar
without a terminal), nor the lighter modules it has no use for (UNUSED: the signals' module without signals, json for
a CSV). The same check on a run long enough for the compiled loop (loop 'auto' picks it where it pays
for numba's start-up: cosim.master.compiled_loop.pays_off) sees numba, so the check is not vacuous. A system file
needs yaml; a good one is read without pydantic (cosim.formats.plainly_valid), and a bad one loads the schema, which
words its refusal."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.master.compiled_loop import NUMBA_START_S, PYTHON_STEP_S, numba_available

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ["numba", "llvmlite", "scipy", "matplotlib", "dask", "distributed", "pydantic", "yaml", "tqdm"]
# and modules of ours or the standard library a run loads only where it uses them (a name with a dot: that module)
UNUSED = ["cosim.master.signals", "json", "difflib", "secrets", "shlex"]

# the CLI in this interpreter; at exit (after main's SystemExit) the modules of argv[2] loaded go to the file argv[1]
SCRIPT = """
import atexit, runpy, sys
report, heavy = sys.argv[1], sys.argv[2].split(",")  # no json here: json is one of the modules looked for


def loaded():
    with open(report, "w") as out:
        out.write(" ".join(sorted(({m.split(".")[0] for m in sys.modules} | set(sys.modules)) & set(heavy))))


atexit.register(loaded)
sys.argv = ["phd-cosim", *sys.argv[3:]]
runpy.run_module("cosim.cli", run_name="__main__")
"""


def heavy_after(tmp_path: Path, *args, exit_code: int = 0, names=tuple(HEAVY + UNUSED)) -> list[str]:
    """Which of `names` (top-level packages, or modules with a dot) a `phd-cosim ARGS` process holds when it exits
    (with exit_code)."""
    report = tmp_path / "loaded.txt"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(report), ",".join(names), *map(str, args)],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=240)
    assert done.returncode == exit_code, done.stderr
    return report.read_text().split()


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_a_one_second_run_loads_no_heavy_library(kind, request, tmp_path):
    fmu = request.getfixturevalue("plant_native_fmu" if kind == "native" else "plant_fmu")
    loaded = heavy_after(tmp_path, "simulate", fmu.path, "--stop-time", "1", "--out", "r.csv", "--quiet")
    assert loaded == ([] if kind == "native" else ["json"])  # nor UNUSED (pythonfmu's fmi2slave imports json)
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 1 + 1001  # header, t = 0 .. 1 s every 1 ms


@pytest.mark.skipif(not numba_available(), reason="needs numba")
def test_a_run_long_enough_for_the_compiled_loop_loads_numba(plant_native_fmu, tmp_path):
    seconds = math.ceil(2 * NUMBA_START_S / PYTHON_STEP_S / 1000)  # 1 ms steps: twice the work where it pays
    loaded = heavy_after(tmp_path, "simulate", plant_native_fmu.path, "--stop-time", seconds,
                         "--output-interval", "1", "--out", "r.csv", "--quiet")
    assert "numba" in loaded


LOOP = ("components:\n  ctrl: {{fmu: {ctrl}}}\n  plant: {{fmu: {plant}}}\n"
        "connections:\n  - {{from: plant.q_meas, to: ctrl.q}}\n  - {{from: plant.qd_meas, to: ctrl.qd}}\n"
        "  - {{from: ctrl.tau, to: plant.tau_cmd}}\n"
        "signals:\n  ctrl.q_des: {{kind: step, time: 0.0, after: 1.0}}\n"
        "experiment: {{stop_time: 0.1, step: {step}}}\n")


def test_a_good_system_file_is_read_without_pydantic(controller_native_fmu, plant_native_fmu, tmp_path):
    (tmp_path / "loop.yaml").write_text(LOOP.format(ctrl=controller_native_fmu.path, plant=plant_native_fmu.path,
                                                    step=0.001))
    loaded = heavy_after(tmp_path, "simulate", "loop.yaml", "--out", "r.csv", "--quiet")
    assert "yaml" in loaded and "pydantic" not in loaded and "numba" not in loaded
    assert "cosim.master.signals" in loaded  # its step signal: the check of UNUSED above is not vacuous


def test_a_bad_system_file_is_refused_by_its_schema(controller_native_fmu, plant_native_fmu, tmp_path):
    (tmp_path / "loop.yaml").write_text(LOOP.format(ctrl=controller_native_fmu.path, plant=plant_native_fmu.path,
                                                    step=-0.001))
    loaded = heavy_after(tmp_path, "simulate", "loop.yaml", "--out", "r.csv", "--quiet", exit_code=2)
    assert {"pydantic", "yaml"} <= set(loaded)


def test_an_ssp_with_a_good_signals_file_is_read_without_pydantic(controller_native_fmu, plant_native_fmu, tmp_path):
    from cosim.fmus.standard_loop import standard_closed_loop
    from cosim.formats.ssp import write_ssp

    write_ssp(standard_closed_loop(controller_native_fmu.path, plant_native_fmu.path, {}, {}), tmp_path / "loop.ssp",
              stop_time=0.1)
    (tmp_path / "loop.signals.yaml").write_text("signals:\n  ctrl.q_des: {kind: step, time: 0.0, after: 1.0}\n"
                                                "record: [plant.q]\nexperiment: {step: 0.001}\n")
    loaded = heavy_after(tmp_path, "simulate", "loop.ssp", "--out", "r.csv", "--quiet")
    assert "yaml" in loaded and "pydantic" not in loaded
    assert (tmp_path / "r.csv").read_text().splitlines()[0] == "time,plant.q"  # the signals file was read


@pytest.mark.parametrize("args, code", [(["--version"], 0), (["simulate", "--help"], 0),
                                        (["simulate", "x.fmu", "--step", "-1"], 2)])
def test_the_version_help_and_bad_options_load_no_numpy_or_fmpy(args, code, tmp_path):
    """The parser needs the algorithms' names alone (cosim.master.algorithm_names), not the algorithms."""
    assert heavy_after(tmp_path, *args, exit_code=code, names=("numpy", "fmpy", "cosim.master.algorithms")) == []


def test_a_run_loads_numpy_and_fmpy(plant_native_fmu, tmp_path):  # the check above is not vacuous
    loaded = heavy_after(tmp_path, "simulate", plant_native_fmu.path, "--stop-time", "0.01", "--out", "r.csv",
                         "--quiet", names=("numpy", "fmpy", "cosim.master.algorithms"))
    assert loaded == ["cosim.master.algorithms", "fmpy", "numpy"]
