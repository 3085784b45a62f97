"""Processes that ran pythonfmu FMUs exit normally (no os._exit, the command line included): cosim.platform.pythonfmu_exit empties each pythonfmu
binary's PyState shared_ptr before the C++ static destructors run, so pythonfmu 0.7.0's ELF destructor no longer
resets a destroyed shared_ptr ("corrupted double-linked list", SIGABRT in about 1 of 8 such processes before).
valgrind sees the stale access deterministically; with the release switched off it must see it."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

RUN = """
import sys
import cosim.master.fmi.fmi2_cs
from cosim.master.execution import SimulationConfig, simulate
from cosim.fmus.standard_loop import standard_closed_loop
ctrl, plant, loop, release = sys.argv[1:]
if release == "off":
    cosim.master.fmi.fmi2_cs.release_at_exit = lambda library: None
for _ in range(2):
    result = simulate(standard_closed_loop(ctrl, plant), SimulationConfig(stop_time=0.3, step=1e-3, progress=False,
                                                                         loop=loop))
print("rows", len(result))
"""


def command(controller_fmu, plant_fmu, loop: str, release: str = "on") -> list[str]:
    return [sys.executable, "-c", RUN, str(controller_fmu.path), str(plant_fmu.path), loop, release]


@pytest.fixture
def loop_ssp(controller_fmu, plant_fmu, tmp_path):
    """The standard loop of the pythonfmu FMUs as an SSP, for runs through the command line."""
    from cosim import standard_closed_loop, write_ssp

    path = tmp_path / "loop.ssp"
    write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path), path, name="loop")
    return path


def cli_command(ssp, out) -> list[str]:
    """`phd-cosim simulate` of both pythonfmu FMUs: the program exits through the interpreter's normal exit."""
    return [sys.executable, "-m", "cosim.cli", "simulate", str(ssp), "--stop-time", "0.3", "--step", "0.001",
            "--out", str(out), "--quiet"]


def environment() -> dict:
    return dict(os.environ, PYTHONPATH=str(ROOT))


@pytest.mark.slow
def test_processes_with_pythonfmu_in_the_compiled_loop_exit_cleanly(controller_fmu, plant_fmu, tmp_path):
    outcomes = []
    for _ in range(6):  # 12 processes, two at a time
        pair = [subprocess.Popen(command(controller_fmu, plant_fmu, "compiled"), cwd=tmp_path, env=environment(),
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
        try:
            for process in pair:
                out, err = process.communicate(timeout=240)
                outcomes.append((process.returncode, out.strip(), err[-300:]))
        finally:
            for process in pair:
                if process.poll() is None:
                    process.kill()
                    process.wait()
    assert outcomes == [(0, "rows 301", "")] * 12


@pytest.mark.slow
def test_the_command_line_with_pythonfmu_fmus_exits_cleanly(loop_ssp, tmp_path):
    outcomes = []
    for round_ in range(6):  # 12 processes, two at a time
        pair = [subprocess.Popen(cli_command(loop_ssp, tmp_path / f"r{round_}{i}.csv"), cwd=tmp_path,
                                 env=environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                for i in range(2)]
        try:
            for process in pair:
                out, err = process.communicate(timeout=240)
                outcomes.append((process.returncode, err[-300:]))
        finally:
            for process in pair:
                if process.poll() is None:
                    process.kill()
                    process.wait()
    assert outcomes == [(0, "")] * 12
    rows = (tmp_path / "r00.csv").read_text().splitlines()
    assert len(rows) == 302 and rows[0].startswith("time,")  # a header and the 301 grid points


def fmu_binary_errors(log: str) -> list[str]:
    """valgrind's 'Invalid ...' records whose innermost frames are in an FMU binary (binaries/linux64/*.so)."""
    records: list[list[str]] = []
    current = None
    for line in log.splitlines():  # "==PID== text"; a record ends at an empty "==PID== " line
        text = line.split("== ", 1)[-1]
        if text.startswith("Invalid"):
            current = [text]
            records.append(current)
        elif current is not None and text.strip():
            current.append(text)
        else:
            current = None
    return ["\n".join(r) for r in records if any("binaries/linux64/" in frame for frame in r[1:4])]


@pytest.mark.slow
@pytest.mark.valgrind
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed (tools/test.sh installs it)")
def test_exit_touches_no_freed_memory_in_pythonfmu_binaries(controller_fmu, plant_fmu, tmp_path):
    logs = {}
    for release in ("on", "off"):
        log = tmp_path / f"valgrind-{release}.txt"
        done = subprocess.run(["valgrind", f"--log-file={log}", *command(controller_fmu, plant_fmu, "python", release)],
                              cwd=tmp_path, env=environment(), capture_output=True, text=True, timeout=850)
        assert done.returncode == 0 and done.stdout.strip() == "rows 301", done.stderr[-500:]
        logs[release] = fmu_binary_errors(log.read_text())
    assert logs["on"] == []
    assert len(logs["off"]) >= 1 and "finalizePythonInterpreter" in logs["off"][0]  # the check is not vacuous


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed (tools/test.sh installs it)")
def test_the_command_line_touches_no_freed_memory_at_exit(loop_ssp, tmp_path):
    log = tmp_path / "valgrind-cli.txt"
    done = subprocess.run(["valgrind", f"--log-file={log}", *cli_command(loop_ssp, tmp_path / "r.csv")],
                          cwd=tmp_path, env=environment(), capture_output=True, text=True, timeout=850)
    assert done.returncode == 0, done.stderr[-500:]
    assert fmu_binary_errors(log.read_text()) == []
