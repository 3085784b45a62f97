"""`simulate --out -`: standard output carries the CSV alone. What FMU code prints (C printf, flushed or left in
stdio's buffer, in every FMI function including fmi2FreeInstance at the end; a pythonfmu FMU's print()) goes to
standard error. The contrast: with --out FILE the same FMU's text does reach standard output (it really prints)."""
from __future__ import annotations

import csv
import io
import uuid

import pytest

from tests.support.hostile_c_fmu import build_hostile_fmu, c_literal, run_cli
from tests.support.plain_fmus import build_plain_fmu

FUNCTIONS = ("fmi2Instantiate", "fmi2SetupExperiment", "fmi2ExitInitializationMode", "fmi2DoStep", "fmi2Terminate",
             "fmi2FreeInstance")


def assert_clock_csv(text: str) -> None:
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0][0] == "time" and len(rows) == 12, rows[:3]
    for t, y in rows[1:]:
        assert abs(float(t) - float(y)) <= 1e-12, (t, y)  # closed form: the clock's output is its time


@pytest.mark.gcc
@pytest.mark.parametrize("flush", [True, False])
def test_a_c_fmus_printf_goes_to_stderr_when_results_go_to_stdout(tmp_path, flush):
    marker = f"fmu-says-{uuid.uuid4().hex[:8]}"
    hooks = {f: f"printf({c_literal(f'{marker} {f},1.5' + chr(10))});" + (" fflush(stdout);" if flush else "")
             for f in FUNCTIONS}
    fmu = build_hostile_fmu(tmp_path, f"Printer{int(flush)}", hooks)
    done = run_cli("simulate", fmu, "--out", "-", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert marker not in done.stdout, done.stdout
    assert_clock_csv(done.stdout)
    for f in FUNCTIONS:
        assert f"{marker} {f}" in done.stderr, (f, done.stderr)
    to_file = run_cli("simulate", fmu, "--out", "r.csv", "--quiet", cwd=tmp_path)  # the contrast
    assert to_file.returncode == 0 and f"{marker} fmi2DoStep" in to_file.stdout, to_file


PRINTING = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {cls}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        print("{marker}", current_time, flush=True)
        self.y = current_time + step_size
        return True
'''


def test_a_pythonfmu_fmus_print_goes_to_stderr_when_results_go_to_stdout(tmp_path):
    marker = f"py-says-{uuid.uuid4().hex[:8]}"
    fmu = build_plain_fmu(tmp_path / "src", "printing_clock", PRINTING.format(cls="PrintingClock", marker=marker))
    done = run_cli("simulate", fmu, "--out", "-", "--stop-time", "1", "--step", "0.1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert marker not in done.stdout and marker in done.stderr, (done.stdout, done.stderr)
    assert_clock_csv(done.stdout)
