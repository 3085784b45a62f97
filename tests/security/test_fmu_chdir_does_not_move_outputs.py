"""An FMU that chdir()s (in fmi2Instantiate, fmi2DoStep or fmi2Terminate) does not move where the tool writes: every
path the user gave is absolute before any FMU loads, and the working directory is put back after the FMU call
(reported in one warning line). simulate, check (--junit, --markdown, --json), sweep --serial and run (a sweep
file) with relative paths; the library keeps the caller's working directory in both loops.

The contrast: loaded by fmpy alone, the same FMU does move the process (the chdir is real)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import uuid
from pathlib import Path

import pytest

from tests.support.hostile_c_fmu import ROOT, build_hostile_fmu, c_literal, run_cli

pytestmark = pytest.mark.gcc

HOOKS = ("fmi2Instantiate", "fmi2DoStep", "fmi2Terminate")


def mover(folder: Path, where: tuple[str, ...], away: Path) -> Path:
    away.mkdir(parents=True, exist_ok=True)
    tag = uuid.uuid4().hex[:8]
    return build_hostile_fmu(folder, f"Mover{tag}", {f: f"chdir({c_literal(str(away))});" for f in where})


def tree(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("where", [(h,) for h in HOOKS] + [HOOKS])
def test_simulate_writes_a_relative_out_where_the_user_stood(tmp_path, where):
    away = tmp_path / f"away-{uuid.uuid4().hex[:6]}"
    fmu = mover(tmp_path / "fmus", where, away)
    work = tmp_path / "work"
    work.mkdir()
    out = Path("sub dir") / f"r-{uuid.uuid4().hex[:6]}.csv"
    (work / "sub dir").mkdir()
    done = run_cli("simulate", fmu, "--out", out, "--quiet", cwd=work)
    assert done.returncode == 0, done.stderr
    assert (work / out).is_file() and tree(away) == [], (tree(work), tree(away))
    for hook in where:  # each change reported, in one line
        said = "a component's step" if hook == "fmi2DoStep" else hook
        lines = [line for line in done.stderr.splitlines() if f"{said} changed the working directory" in line]
        assert lines and str(away) in lines[0] and str(work) in lines[0], done.stderr


def test_the_library_keeps_the_callers_working_directory_in_both_loops(tmp_path):
    away = tmp_path / "away"
    fmu = mover(tmp_path, HOOKS, away)
    script = textwrap.dedent(f"""
        import os, warnings
        from cosim.master.execution import SimulationConfig, simulate
        from cosim.master.system import Component, System
        warnings.simplefilter("ignore")
        for loop in ("python", "compiled"):
            before = os.getcwd()
            simulate(System(components=(Component("c", {str(fmu)!r}, {{}}),)),
                     SimulationConfig(stop_time=1.0, step=0.1, loop=loop))
            print(loop, os.getcwd() == before)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.stdout.split() == ["python", "True", "compiled", "True"], (done.stdout, done.stderr)


def test_fmpy_alone_is_moved_by_the_same_fmu(tmp_path):
    """The contrast: the chdir in fmi2Instantiate is real."""
    away = tmp_path / "away"
    fmu = mover(tmp_path, ("fmi2Instantiate",), away)
    script = textwrap.dedent(f"""
        import os
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description({str(fmu)!r})
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract({str(fmu)!r}, {str(tmp_path / 'unzipped')!r}),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
        slave.instantiate()
        print(os.getcwd())
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.stdout.strip() == str(away), (done.stdout, done.stderr)


SYSTEM_SCENARIO = """kind: system
name: mover check
ssp: loop.ssp
simulation: {step: 0.1, stop_time: 1.0, algorithm: gauss-seidel}
response: {variable: clock.y, target: 1.0}
expect:
  - {name: the clock reaches the end, metric: final_error, max: 1.0e-9}
"""

SWEEP = """kind: sweep
name: mover sweep
system: loop.ssp
step: {input: clock.u, target: 1.0}
simulation: {stop_time: 1.0, step: 0.1, algorithm: gauss-seidel}
parameters:
  grid:
    clock.k: [1.0, 2.0, 3.0]
metrics: [final_error]
observe: {response: clock.y}
"""


@pytest.fixture
def mover_project(tmp_path) -> tuple[Path, Path]:
    """(work folder holding loop.ssp of one moving clock and the scenario files, the folder the FMU moves to)."""
    away = tmp_path / "away"
    fmu = mover(tmp_path / "fmus", HOOKS, away)
    work = tmp_path / "work"
    work.mkdir()
    (work / "system.yaml").write_text(f"components:\n  clock: {{fmu: {fmu}}}\n"
                                      "experiment: {stop_time: 1.0, step: 0.1}\n")
    made = run_cli("ssp", "system.yaml", "--out", "loop.ssp", cwd=work)
    assert made.returncode == 0, made.stderr
    (work / "check.yaml").write_text(SYSTEM_SCENARIO)
    (work / "sweep.yaml").write_text(SWEEP)
    return work, away


def test_check_writes_its_relative_reports_where_the_user_stood(mover_project):
    work, away = mover_project
    (work / "r").mkdir()
    done = run_cli("check", "check.yaml", "--junit", "r/j.xml", "--markdown", "r/m.md", "--json", "r/v.json",
                   "--workers", "1", cwd=work)
    assert done.returncode == 0, (done.stdout, done.stderr)
    assert all((work / "r" / name).is_file() for name in ("j.xml", "m.md", "v.json")), tree(work)
    assert tree(away) == [], tree(away)
    assert "PASS" in done.stdout


@pytest.mark.parametrize("command", [("sweep", "--serial"), ("run",)])
def test_sweeps_write_a_relative_out_where_the_user_stood(mover_project, command):
    work, away = mover_project
    extra = ["--workers", "1"] if command == ("run",) else []
    done = run_cli(command[0], "sweep.yaml", *command[1:], "--out", "maps/m", "--quiet", *extra, cwd=work,
                   timeout=240)
    assert done.returncode == 0, (done.stdout, done.stderr)
    rows = (work / "maps" / "m" / "results.csv").read_text().splitlines()
    assert len(rows) == 4 and all(",ok," in row for row in rows[1:]), rows
    assert tree(away) == [], tree(away)
