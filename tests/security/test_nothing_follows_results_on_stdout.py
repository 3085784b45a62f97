"""`simulate --out -`: nothing reaches standard output after the CSV, not even what runs at interpreter exit, after
the command ended: a plain pythonfmu FMU's atexit hook that prints, and a C FMU's atexit() handler that printf()s
(fd 1 stays on standard error for the rest of the process; cosim.platform.results_stdout). Both texts do appear, on
standard error (they really print)."""
from __future__ import annotations

import uuid

import pytest

from tests.security.test_fmu_output_stays_out_of_results_on_stdout import assert_clock_csv
from tests.support.hostile_c_fmu import build_hostile_fmu, c_literal, run_cli
from tests.support.plain_fmus import build_plain_fmu

ATEXIT_PRINTER = '''
import atexit
import sys

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class AtexitPrinter(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        atexit.register(lambda: (print("{marker}"), sys.stdout.flush()))

    def do_step(self, current_time, step_size):
        self.y = current_time + step_size
        return True
'''


def test_a_pythonfmu_fmus_atexit_print_never_follows_the_csv(tmp_path):
    marker = f"py-atexit-{uuid.uuid4().hex[:8]}"
    fmu = build_plain_fmu(tmp_path / "src", "atexit_printer", ATEXIT_PRINTER.format(marker=marker))
    done = run_cli("simulate", fmu, "--out", "-", "--stop-time", "1", "--step", "0.1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert marker not in done.stdout and marker in done.stderr, (done.stdout[-200:], done.stderr[-500:])
    assert_clock_csv(done.stdout)


@pytest.mark.gcc
def test_a_c_fmus_atexit_printf_never_follows_the_csv(tmp_path):
    marker = f"c-atexit-{uuid.uuid4().hex[:8]}"
    # a GCC nested function using nothing of its caller's frame: a plain function pointer, valid at exit
    hook = (f"void bye(void) {{ printf({c_literal(marker + chr(10))}); fflush(stdout); }} "
            "static int registered; if (!registered) { registered = 1; atexit(bye); }")
    fmu = build_hostile_fmu(tmp_path, "AtexitC", {"fmi2Instantiate": hook})
    done = run_cli("simulate", fmu, "--out", "-", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert marker not in done.stdout and marker in done.stderr, (done.stdout[-200:], done.stderr[-500:])
    assert_clock_csv(done.stdout)
    to_file = run_cli("simulate", fmu, "--out", "r.csv", "--quiet", cwd=tmp_path)  # the contrast: it prints to stdout
    assert to_file.returncode == 0 and marker in to_file.stdout, to_file
