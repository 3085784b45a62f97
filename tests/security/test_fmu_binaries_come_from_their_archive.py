"""The binary an FMU loads is binaries/<platform>/<modelIdentifier>.so of its own archive, and it must offer every
FMI 2.0 co-simulation function: a modelIdentifier that is not a C identifier (absolute, with '/', '..', a space)
is refused before any library is loaded (the library it points at, outside the archive, never runs); a binary
named otherwise, or one lacking a function, is refused in one line naming the FMU and what is missing (exit 2).
The contrast: the library outside would run if loaded (its constructor writes a marker), and a well-formed FMU runs."""
from __future__ import annotations

import random
import subprocess
import sys

import pytest

from tests.support.hostile_c_fmu import _FUNCTIONS, _REFUSING, HEADERS, build_hostile_fmu, run_cli

pytestmark = pytest.mark.gcc


def outside_library(tmp_path):
    """A library outside any archive whose constructor creates `marker` when it is loaded."""
    marker = tmp_path / "outside-ran"
    fmu = build_hostile_fmu(tmp_path / "outside", "Outside", {})
    source = (tmp_path / "outside" / "Outside.c")
    source.write_text(source.read_text() + f'\n__attribute__((constructor)) static void ran(void) '
                      f'{{ FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n')
    library = tmp_path / "outside" / "Outside.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-I", str(HEADERS), "-o", str(library), str(source)], check=True)
    return fmu, library, marker


@pytest.mark.parametrize("form", ["absolute", "dots", "slash", "space"])
def test_a_model_identifier_that_is_a_path_is_refused_before_anything_loads(tmp_path, form):
    _, library, marker = outside_library(tmp_path)
    stem = str(library.with_suffix(""))
    identifier = {"absolute": stem, "dots": "../" * 12 + stem.lstrip("/"), "slash": "sub/Outside",
                  "space": "Out side"}[form]
    fmu = build_hostile_fmu(tmp_path, f"Path{form}", identifier=identifier, binary_name="Outside",
                            extra_members={"binaries/linux64/sub/Outside.so": library.read_bytes()})
    done = run_cli("simulate", fmu, "--out", "r.csv", cwd=tmp_path)
    assert done.returncode == 2, (done.returncode, done.stderr)
    line, = done.stderr.splitlines()
    assert f"modelIdentifier {identifier!r} is not allowed" in line and fmu.name in line, line
    assert not marker.exists()


def test_the_outside_library_runs_when_it_is_loaded(tmp_path):
    """The contrast: loading the library does create the marker (the refusal above is what keeps it away)."""
    _, library, marker = outside_library(tmp_path)
    subprocess.run([sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(library)!r})"], check=True)
    assert marker.exists()


def test_a_binary_named_otherwise_is_refused_naming_the_expected_name(tmp_path):
    fmu = build_hostile_fmu(tmp_path, "Expected", binary_name="SomethingElse")
    done = run_cli("simulate", fmu, "--out", "r.csv", cwd=tmp_path)
    assert done.returncode == 2, (done.returncode, done.stderr)
    line, = done.stderr.splitlines()
    assert "has no binaries/linux64/Expected.so" in line and "SomethingElse.so" in line and "Expected.fmu" in line


REQUIRED = sorted(set(_FUNCTIONS) | set(_REFUSING))


@pytest.mark.parametrize("missing", random.Random(25).sample(REQUIRED, 5) + ["fmi2DoStep", "fmi2Instantiate"])
def test_a_binary_lacking_an_fmi_function_is_refused_naming_it(tmp_path, missing):
    fmu = build_hostile_fmu(tmp_path, f"Lacks{missing[4:]}", omit={missing})
    done = run_cli("simulate", fmu, "--out", "r.csv", cwd=tmp_path)
    assert done.returncode == 2, (done.returncode, done.stderr)
    line, = done.stderr.splitlines()
    assert f"lacks the FMI 2.0 function {missing}" in line and f"Lacks{missing[4:]}" in line, line
    assert "Error:" not in line  # not the last-resort "TypeName: ..." line


def test_a_complete_fmu_runs(tmp_path):
    fmu = build_hostile_fmu(tmp_path, "Complete")
    done = run_cli("simulate", fmu, "--out", "r.csv", "--quiet", cwd=tmp_path)
    assert done.returncode == 0 and (tmp_path / "r.csv").is_file(), done.stderr
