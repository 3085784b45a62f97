"""Clock connections in a cycle (an FMU's output clock to its own triggered input clock too) are refused in one
line naming the connections (exit 2), before any instance: by `simulate` of the system file and of its SSP, and by
`ssp` / write_ssp before anything is written (what a run of the SSP would refuse is not written).

The FMU is our Supervisor3 (output clock `alarm`) with a triggered input clock `trig` added to its model
description: refused before it would run."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import cosim.formats.ssp.writer as writer
from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, Connection, System
from tests.support.fmu_variants import model_description_variant as variant

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.gcc, pytest.mark.timeout(120)]
ALARM = '<Clock name="alarm" valueReference="5"'
TRIG = ('<Clock name="trig" valueReference="99" causality="input" variability="discrete" '
        'intervalVariability="triggered"/>\n    ')
TAIL = ("; this master activates clocks in the order of their connections (sources first), so no clock connection "
        "may lead back to its own component")
CASES = {"self-loop": ([("a.alarm", "a.trig")], "a.alarm -> a.trig"),
         "two FMUs": ([("a.alarm", "b.trig"), ("b.alarm", "a.trig")], "a.alarm -> b.trig, b.alarm -> a.trig")}


@pytest.fixture(scope="module")
def two_way(fmi3_supervisor_fmu, tmp_path_factory):
    return variant(fmi3_supervisor_fmu.path, tmp_path_factory.mktemp("two_way"), ALARM, TRIG + ALARM)


def _cli(*args, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=100)


def _system_file(tmp_path, fmu, links) -> Path:
    path = tmp_path / "cyc.yaml"
    lines = ["components:", f"  a: {{fmu: {fmu}}}", f"  b: {{fmu: {fmu}}}", "connections:"]
    lines += [f"  - {{from: {s}, to: {t}}}" for s, t in links]
    lines += ["record: [a.x]", "experiment: {stop_time: 1.0, step: 0.05}", ""]
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize("case", CASES)
def test_ssp_refuses_a_clock_cycle_before_writing(two_way, tmp_path, case):
    links, named = CASES[case]
    system = _system_file(tmp_path, two_way, links)
    out = tmp_path / "cyc.ssp"
    done = _cli("ssp", system, "--out", out, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [f"phd-cosim ssp: {system}: the clock connections form a cycle: {named}{TAIL}; "
                                        "such a system cannot be written to an SSP (its run would be refused)"]
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["cyc.yaml"]


@pytest.mark.parametrize("case", CASES)
def test_simulate_refuses_a_clock_cycle_in_one_line(two_way, tmp_path, case):
    links, named = CASES[case]
    system = _system_file(tmp_path, two_way, links)
    done = _cli("simulate", system, "--out", tmp_path / "rows.csv", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [f"phd-cosim simulate: {system}: the clock connections form a cycle: "
                                        f"{named}{TAIL}"]


def test_write_ssp_refuses_a_self_loop(two_way, tmp_path):
    system = System(components=(Component("a", two_way),), connections=(Connection("a.alarm", "a.trig"),))
    with pytest.raises(ValueError, match=r"^the clock connections form a cycle: a\.alarm -> a\.trig; "):
        write_ssp(system, tmp_path / "cyc.ssp")
    assert not (tmp_path / "cyc.ssp").exists()
    chain = System(components=(Component("a", two_way), Component("b", two_way)),
                   connections=(Connection("a.alarm", "b.trig"),))
    assert write_ssp(chain, tmp_path / "chain.ssp").exists()  # no cycle: written


def test_an_ssp_with_a_clock_cycle_is_refused_when_run(two_way, tmp_path, monkeypatch):
    """An SSP of another tool may hold a cycle: its run is refused in one line (the same as the system file's)."""
    monkeypatch.setattr(writer, "check_writable", lambda *a, **k: None)
    system = System(components=(Component("a", two_way),), connections=(Connection("a.alarm", "a.trig"),))
    ssp = write_ssp(system, tmp_path / "cyc.ssp", stop_time=1.0)
    done = _cli("simulate", ssp, "--step", "0.05", "--out", tmp_path / "rows.csv", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1 and f"the clock connections form a cycle: a.alarm -> a.trig{TAIL}" \
        in done.stderr, done.stderr
