"""An FMU's log message is shown as written, never used as a printf format: a C FMU that calls the logger with
conversions and no arguments ("%s %n", generated mixes), a pythonfmu FMU whose self.log text or exception text holds
'%', in fmi2Instantiate, fmi2DoStep (Python and compiled loops) and fmi2Terminate. The run ends normally with every
row (y = time, the clock's closed form); a failing call's message is quoted verbatim ("%%" read as "%").

The must-fail case: fmpy's own callbacks (its native logger proxy expands the format) on the same FMU crash the
process, so the FMU is as hostile as claimed."""
from __future__ import annotations

import csv
import os
import random
import subprocess
import sys
import textwrap

import pytest

from tests.support.hostile_c_fmu import ROOT, build_hostile_fmu, c_literal, run_cli
from tests.support.plain_fmus import build_plain_fmu

pytestmark = pytest.mark.gcc

CONVERSIONS = ["%s", "%n", "%d", "%f", "%p", "%.*s", "%x", "%ls", "%99999s", "%lf", "%c"]


def hostile_formats(seed: int, count: int = 4) -> list[str]:
    """Messages mixing conversions (no arguments will follow) with words, drawn from `seed`."""
    rng = random.Random(seed)
    words = ["done", "100", "x =", "step", "ok", "{0}", "{}", "%(name)s"]
    return [" ".join(rng.choice(CONVERSIONS + words) for _ in range(rng.randint(2, 7))) + " " + rng.choice(CONVERSIONS)
            for _ in range(count)]


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def assert_clock(path, stop_time=1.0, step=0.1):
    header, rows = read_rows(path)
    assert header[0] == "time" and len(rows) == round(stop_time / step) + 1, (header, len(rows))
    for t, y in rows:
        assert abs(y - t) <= 1e-12, (t, y)  # closed form: the clock's output is the time it reached


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_a_c_fmus_conversions_without_arguments_do_not_crash_the_host(tmp_path, seed, loop):
    messages = hostile_formats(seed)
    hooks = {"fmi2Instantiate": f"LOG({c_literal(messages[0])});", "fmi2DoStep": f"LOG({c_literal(messages[1])});",
             "fmi2ExitInitializationMode": f"LOG({c_literal(messages[2])});",
             "fmi2Terminate": f"LOG({c_literal(messages[3])});"}
    fmu = build_hostile_fmu(tmp_path, f"Fmt{seed}{loop}", hooks)
    done = run_in_library(fmu, loop)
    assert done.returncode == 0, (done.returncode, done.stderr)
    assert done.stdout.split() == [f"{n / 10!r}" for n in range(11)], done.stdout  # y = time at every row
    done = run_cli("simulate", fmu, "--out", "r.csv", "--quiet", cwd=tmp_path)  # the CLI's way (auto loop)
    assert done.returncode == 0, (done.returncode, done.stderr)
    assert_clock(tmp_path / "r.csv")


def run_in_library(fmu, loop: str) -> subprocess.CompletedProcess:
    """cosim's simulate on `loop` in a subprocess; prints the clock's y per row, rounded to 12 digits."""
    script = textwrap.dedent(f"""
        from cosim.master.execution import SimulationConfig, simulate
        from cosim.master.system import Component, System
        r = simulate(System(components=(Component("c", {str(fmu)!r}, {{}}),), record=("c.y",)),
                     SimulationConfig(stop_time=1.0, step=0.1, loop={loop!r}))
        print(*(repr(round(float(y), 12)) for y in r["c.y"]))
    """)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_a_failing_calls_message_is_quoted_as_written(tmp_path):
    written = "bad %s %n at 100%% of %d"
    hooks = {"fmi2DoStep": f'if (t >= 0.45) {{ in->cb->logger(in->cb->componentEnvironment, in->name, fmi2Error, '
                           f'"logStatusError", {c_literal(written)}); return fmi2Error; }}'}
    fmu = build_hostile_fmu(tmp_path, "FailsLoudly", hooks)
    done = run_cli("simulate", fmu, "--out", "r.csv", "--quiet", cwd=tmp_path)
    assert done.returncode == 1, (done.returncode, done.stderr)
    assert "fmi2DoStep returned Error at t = 0.5 s: bad %s %n at 100% of %d" in done.stderr, done.stderr
    assert_clock(tmp_path / "r.csv", stop_time=0.5)  # the rows before the failure


def test_fmpys_own_logger_proxy_crashes_on_the_same_fmu(tmp_path):
    """The contrast: the FMU really is hostile to a host that formats its messages (fmpy's default callbacks)."""
    fmu = build_hostile_fmu(tmp_path, "FmtProxy", {"fmi2Instantiate": 'LOG("%s %s %s %s %s %n %n %n");'})
    script = textwrap.dedent(f"""
        from fmpy import simulate_fmu
        simulate_fmu({str(fmu)!r}, stop_time=0.2, step_size=0.1, logger=None)
        print("survived")
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and "survived" not in done.stdout, (done.returncode, done.stdout, done.stderr)


PYTHONFMU_LOGS = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {cls}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.log({first!r})

    def do_step(self, current_time, step_size):
        self.log({second!r})
        self.y = current_time + step_size
        if {fail} and current_time >= 0.45:
            raise RuntimeError({third!r})
        return True
'''


@pytest.mark.parametrize("fail", [False, True])
def test_a_pythonfmu_fmus_log_and_exception_texts_with_percent_are_shown_as_written(tmp_path, fail):
    messages = hostile_formats(7 + fail, 3)
    name = f"PercentLogs{int(fail)}"
    script = PYTHONFMU_LOGS.format(cls=name, first="100%s done %n " + messages[0], second=messages[1],
                                   third="exception 100%s %n " + messages[2], fail=fail)
    fmu = build_plain_fmu(tmp_path / "src", f"percent_logs_{int(fail)}", script)
    done = run_cli("simulate", fmu, "--out", "r.csv", "--quiet", "--stop-time", "1", "--step", "0.1", cwd=tmp_path)
    if not fail:
        assert done.returncode == 0, (done.returncode, done.stderr)
        assert_clock(tmp_path / "r.csv")
        return
    assert done.returncode == 1, (done.returncode, done.stderr)  # one failure line, no crash
    assert "fmi2DoStep returned Fatal at t = 0.5 s" in done.stderr, done.stderr  # (pythonfmu drops the text)
    assert_clock(tmp_path / "r.csv", stop_time=0.5)
