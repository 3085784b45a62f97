"""The same PHDController.fmu gives identical tau sequences in fmpy, ecos (ecospy) and OSP libcosim (libcosimpy),
and runs in a host that is not a Python process (the `ecos` binary) with the recipe of `phd-cosim host-env`.

System: SignalSource (test FMU, outputs fixed functions of time) -> PHDController, Jacobi coupling, 1 ms step.
"""
import csv
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, Connection, System
from tests.support.other_hosts import ecos_run, libcosim_run

pytestmark = pytest.mark.hosts
H, STEPS = 1e-3, 400
SIGNALS = ("q_des", "qd_des", "q", "qd")
PARAMS = {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05, "wc": 120.0, "tau_max": 40.0}


def run_fmpy(src_fmu, ctrl_fmu):
    """Plain Jacobi loop; initial outputs propagated before the first step. tau at t = 0, h, ..., STEPS*h."""
    src, ctrl = src_fmu.instance("src"), ctrl_fmu.instance("ctrl")
    try:
        src.initialize()
        ctrl.initialize(**PARAMS, **{n: src.get(n) for n in SIGNALS})
        taus = [ctrl.get("tau")]
        for n in range(STEPS):
            ctrl.set(**{name: src.get(name) for name in SIGNALS})
            ctrl.step(n * H, H)
            src.step(n * H, H)
            taus.append(ctrl.get("tau"))
    finally:
        src.free()
        ctrl.free()
    return np.array(taus)


def run_other(run, src_fmu, ctrl_fmu):
    return run("ctrl.tau", STEPS, H, fmus={"src": src_fmu, "ctrl": ctrl_fmu},
               connections=[(f"src.{n}", f"ctrl.{n}") for n in SIGNALS], values={"ctrl": PARAMS})


@pytest.fixture(scope="module")
def fmpy_taus(signal_source_fmu, controller_fmu):
    taus = run_fmpy(signal_source_fmu, controller_fmu)
    assert np.ptp(taus) > 10.0 and np.any(np.diff(np.sign(np.diff(taus))) != 0)  # a non-trivial sequence
    return taus


def test_ecos_gives_identical_tau(signal_source_fmu, controller_fmu, fmpy_taus):
    ecos = run_other(ecos_run, signal_source_fmu, controller_fmu)
    assert np.array_equal(ecos, fmpy_taus), np.max(np.abs(ecos - fmpy_taus))


def test_libcosim_gives_identical_tau(signal_source_fmu, controller_fmu, fmpy_taus):
    libcosim = run_other(libcosim_run, signal_source_fmu, controller_fmu)
    assert np.array_equal(libcosim, fmpy_taus[1:]), np.max(np.abs(libcosim - fmpy_taus[1:]))


def test_non_python_host_runs_the_fmu_with_the_documented_recipe(signal_source_fmu, controller_fmu, fmpy_taus,
                                                                tmp_path):
    """The `ecos` command-line binary, with `phd-cosim host-env`'s variables added to its environment."""
    import ecospy

    binary = tmp_path / "ecos"
    shutil.copy(Path(ecospy.__file__).parent / "binaries" / "ecos", binary)  # shipped without its run bit
    binary.chmod(binary.stat().st_mode | stat.S_IXUSR)
    system = System(components=(Component("src", signal_source_fmu.path),
                                Component("ctrl", controller_fmu.path, PARAMS)),
                    connections=tuple(Connection(f"src.{n}", f"ctrl.{n}") for n in SIGNALS))
    ssp = write_ssp(system, tmp_path / "system.ssp")
    recipe = subprocess.run([sys.executable, "-m", "cosim.cli", "host-env"], capture_output=True, text=True,
                            check=True).stdout
    env = dict(os.environ)
    for line in recipe.splitlines():
        name, value = line.removeprefix("export ").split("=", 1)
        env[name] = value
    run = subprocess.run([str(binary), "simulate", "--path", str(ssp), "--stepSize", str(H),
                          "--stopTime", str(STEPS * H), "--parameterSet", "initialValues", "-l", "warn"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    results = tmp_path / "system.csv"
    assert run.returncode == 0 and results.is_file(), run.stdout + run.stderr
    with results.open() as f:
        rows = list(csv.DictReader(f, skipinitialspace=True))
    times = np.array([float(r["time"]) for r in rows])
    taus = np.array([float(r["ctrl::tau[REAL]"]) for r in rows])
    assert len(rows) >= STEPS - 1 and np.allclose(times, np.arange(len(rows)) * H, atol=1e-12)
    assert np.allclose(taus, fmpy_taus[:len(rows)], rtol=0, atol=6e-7)  # its CSV keeps 6 decimals
