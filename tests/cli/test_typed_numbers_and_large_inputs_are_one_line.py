"""Every numeric option of every command is read by one number reader (cosim.platform.number_text): ASCII
digits only, no `_` (Python reads `1_0` as 10 and `١` as 1), refused in one line naming the option (exit 2) and
accepted in plain digits. Patterns typed by users (`check -k`, `plot VAR`, `--record`) are bounded in length
(fnmatch's translation is quadratic: 50 kB of `[*` took 50 s), and a system of 50,000 recorded outputs is wired in
linear time: its values are the closed form y_i = i."""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim.cli import options
from cosim.cli.program import make_parser
from cosim.platform.globs import MAX_PATTERN
from tests.support.plain_fmus import build_plain_fmu

ROOT = Path(__file__).resolve().parents[2]
NOT_PLAIN = ["\u0661", "\uff11", "1_0", "\u0661\u066b\u0665"]  # Arabic-Indic 1, full-width 1, 1_0, Arabic 1.5


def numeric_options() -> list[tuple[str, str, object]]:
    """(command, option, its type) for every option typed by cosim.cli.options' number readers."""
    found = []

    def walk(parser, command):
        for action in parser._actions:  # noqa: SLF001 - argparse has no public walk
            if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
                for name, sub in action.choices.items():
                    walk(sub, f"{command} {name}".strip())
            elif action.option_strings and getattr(action.type, "__module__", None) == options.__name__:
                found.append((command, action.option_strings[-1], action.type))
    walk(make_parser(), "")
    return found


def test_the_number_readers_cover_every_numeric_option():
    """A numeric option typed with plain float or int (which take `1_0` and `١`) would be missing here."""
    def walk(parser):
        for action in parser._actions:  # noqa: SLF001
            if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
                for sub in action.choices.values():
                    yield from walk(sub)
            elif action.type in (float, int):
                yield action.option_strings
    assert list(walk(make_parser())) == []
    names = {(command, option) for command, option, _ in numeric_options()}
    for expected in [("simulate", "--step"), ("simulate", "--stop-time"), ("simulate", "--timeout"),
                     ("simulate", "--discard-retries"), ("check", "--workers"), ("sweep", "--workers")]:
        assert expected in names


@pytest.mark.parametrize("command, option, kind", numeric_options(), ids=lambda v: v if isinstance(v, str) else "")
def test_a_numeric_option_takes_ascii_digits_only(command, option, kind):
    kind("1")  # the contrast: plain digits are read (every numeric option allows 1)
    for text in NOT_PLAIN:
        with pytest.raises(argparse.ArgumentTypeError, match="not"):
            kind(text)


@pytest.mark.parametrize("text", NOT_PLAIN)
def test_the_command_line_refuses_them_in_one_line(tmp_path, text):
    (tmp_path / "x.fmu").write_bytes(b"not read: the options are checked first")
    for args in (["simulate", "x.fmu", "--timeout", text], ["simulate", "x.fmu", "--step", text],
                 ["check", "x.fmu", "--workers", text]):
        done, _ = run(*args, cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        assert done.stderr.count("\n") == 1 and f"argument {args[2]}" in done.stderr and repr(text) in done.stderr


@pytest.mark.parametrize("variable, value", [("PHD_COSIM_XML_MAX_MB", "\u0661\u0660"),
                                             ("PHD_COSIM_ARCHIVE_MAX_MEMBERS", "1_0")])
def test_the_limit_variables_read_numbers_the_same_way(tmp_path, variable, value):
    import zipfile

    fmu = tmp_path / "x.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.writestr("modelDescription.xml", "<fmiModelDescription/>")
    env = {**os.environ, "PYTHONPATH": str(ROOT), variable: value}
    done = subprocess.run([sys.executable, "-m", "cosim.cli", "info", str(fmu)], capture_output=True, text=True,
                          env=env, cwd=tmp_path)
    assert done.returncode == 2 and variable in done.stderr and repr(value) in done.stderr, done.stderr


def one_line_refusal(done, *words):
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
    assert len(done.stderr) < 400, done.stderr
    for word in words:
        assert word in done.stderr, done.stderr


def run(*args, cwd):
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    return done, time.perf_counter() - started


def test_a_50_kb_k_pattern_is_refused_at_once_naming_its_size_and_the_limit(tmp_path):
    pattern = "[*" * 25_000
    done, seconds = run("check", ROOT / "examples" / "ci" / "phd_on_my_inertias.yaml", "-k", pattern, cwd=tmp_path)
    one_line_refusal(done, "-k", "50000 characters", f"at most {MAX_PATTERN}")
    assert seconds < 30  # it took 50 s of fnmatch before, plus the start-up


def test_a_k_pattern_within_the_limit_is_used(tmp_path):
    done, _ = run("check", ROOT / "examples" / "ci" / "phd_on_my_inertias.yaml", "-k", "[*" * 400, cwd=tmp_path)
    one_line_refusal(done, "no expectations found", "matching -k")


WIDE = """
from pythonfmu import Fmi2Causality, Fmi2Slave, Real

N = {n}


class WideOutputs(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range(N):
            setattr(self, f"y{{i}}", float(i))
            self.register_variable(Real(f"y{{i}}", causality=Fmi2Causality.output))

    def do_step(self, t, dt):
        return True
"""


@pytest.fixture(scope="module")
def wide(tmp_path_factory):
    return build_plain_fmu(tmp_path_factory.mktemp("wide"), "wide_outputs_50k", WIDE.format(n=50_000))


def test_patterns_for_plot_and_record_are_bounded(wide, tmp_path):
    long = "y*" * 600
    done, _ = run("simulate", wide, "--record", long, "--stop-time", "1", "--step", "1", "--out", "r.csv",
                  cwd=tmp_path)
    one_line_refusal(done, "--record", "characters)", f"at most {MAX_PATTERN}")
    (tmp_path / "r.csv").write_text("time,a.y1,a.y2\n0,1,2\n1,1,2\n")
    done, _ = run("plot", "r.csv", long, "--out", "f.png", cwd=tmp_path)
    one_line_refusal(done, "variable", "1200 characters", f"at most {MAX_PATTERN}")
    done, _ = run("plot", "r.csv", "a.y*", "--out", "f.png", cwd=tmp_path)  # the contrast
    assert done.returncode == 0, done.stderr


def test_50000_recorded_outputs_are_wired_in_linear_time(wide, tmp_path):
    """CPU time of the child (not wall time: the machine is shared): quadratic wiring took about 30 s here."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done, _ = run("simulate", wide, "--stop-time", "1", "--step", "0.5", "--out", "r.csv", "--quiet", cwd=tmp_path)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert done.returncode == 0, done.stderr
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert cpu < 20, cpu
    header, *rows = (tmp_path / "r.csv").read_text().splitlines()
    names = header.split(",")
    assert len(names) == 50_001 and names[1] == "WideOutputs.y0" and names[-1] == "WideOutputs.y49999"
    last = rows[-1].split(",")
    assert [float(c) for c in last[1:]] == [float(i) for i in range(50_000)]


GAIN = """
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class HugeNumberGain(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.y, self.k = 1.5, 0.0, 2.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))

    def do_step(self, t, dt):
        self.y = self.k * self.u
        return True
"""


@pytest.mark.parametrize("digits", [400, 5000])
def test_a_set_value_too_large_for_a_float_is_one_short_line(tmp_path, digits):
    """10**400 - 1 overflowed float() in the last-resort handler (exit 1); 5000 digits are past Python's int."""
    fmu = build_plain_fmu(tmp_path, f"huge_number_gain_{digits}", GAIN)
    done, _ = run("simulate", fmu, "--set", "k=" + "9" * digits, "--stop-time", "0.1", "--step", "0.05", "--out",
                  "r.csv", cwd=tmp_path)
    one_line_refusal(done, "--set", "HugeNumberGain.k", "characters)", "finite number")
    done, _ = run("simulate", fmu, "--set", "k=3", "--stop-time", "0.1", "--step", "0.05", "--out", "r.csv",
                  cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "r.csv").read_text().splitlines()[-1].split(",")[-1] == "4.5"  # y = k u = 3 * 1.5
