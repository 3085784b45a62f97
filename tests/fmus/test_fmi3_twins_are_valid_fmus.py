"""The FMI 3.0 twins (`phd-cosim build --fmi 3`): each passes `fmpy validate`, keeps the FMI 2.0 twin's variables
(one list: names, value references, units, start values), carries its sources with a buildDescription.xml that
compiles on its own, and has linux64 and win64 binaries exporting every FMI 3.0 function of the standard's
header (and nothing of the model's own)."""
from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest
from fmpy.validation import validate_fmu

from cosim.fmus.native_build import COMMON
from tests.support.fmi3_fixtures import controller_clocked_fmu, controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401
from tests.support.pe_file import read_pe

pytestmark = pytest.mark.gcc
MINGW = "x86_64-w64-mingw32-gcc"
TWINS = {"controller_fmi3_fmu": "controller_native_fmu", "controller_clocked_fmu": "controller_native_fmu",
         "plant_fmi3_fmu": "plant_native_fmu"}
# every function the standard's headers declare (copied from FMPy's c-code/): the function types and the names
FMI3_FUNCTIONS = set(re.findall(r"(fmi3\w+)TYPE\s*\(", (COMMON / "fmi3FunctionTypes.h").read_text()))
FMI3_NAMES = set(re.findall(r"#define\s+(fmi3\w+)\s+fmi3FullName", (COMMON / "fmi3Functions.h").read_text()))


def test_the_headers_give_the_whole_fmi3_api():
    assert FMI3_FUNCTIONS == FMI3_NAMES and len(FMI3_FUNCTIONS) == 75 and {"fmi3DoStep", "fmi3SetClock", "fmi3GetIntervalDecimal",
                                          "fmi3UpdateDiscreteStates", "fmi3InstantiateCoSimulation"} <= FMI3_FUNCTIONS


@pytest.mark.parametrize("name", TWINS)
def test_fmpy_validate_finds_no_problem(request, name):
    assert validate_fmu(str(request.getfixturevalue(name).path)) == []


@pytest.mark.hosts
@pytest.mark.parametrize("name", TWINS)
def test_fmutool_check_passes(request, name):
    run = subprocess.run(["fmutool", "-input", str(request.getfixturevalue(name).path), "-check"],
                         capture_output=True, text=True, timeout=120)
    out = run.stdout + run.stderr
    assert run.returncode == 0 and "compliant with FMI-3.0" in out and "No semantic error" in out, out


@pytest.mark.parametrize("name", TWINS)
def test_every_float64_has_a_declared_unit_and_every_variable_a_description(request, name):
    md = request.getfixturevalue(name).md
    units = {u.name for u in md.unitDefinitions}
    assert all(v.description for v in md.modelVariables)
    assert all(v.unit in units for v in md.modelVariables if v.type == "Float64")


def test_fmpy_validate_is_not_vacuous(controller_clocked_fmu, tmp_path):
    """The same FMU with its independent variable removed fails validation."""
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(controller_clocked_fmu.path) as source, zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'<Float64 name="time"[^>]*/>', b"", data)
            target.writestr(item, data)
    assert "Exactly one independent variable must be defined." in validate_fmu(str(broken))


@pytest.mark.parametrize("name", TWINS)
def test_the_variables_are_the_fmi2_twins(request, name):
    fmu3, fmu2 = request.getfixturevalue(name), request.getfixturevalue(TWINS[name])
    assert fmu3.md.fmiVersion == "3.0" and fmu2.md.fmiVersion == "2.0"
    types = {"Real": "Float64", "Integer": "Int32"}
    variables2 = [(v.name, v.valueReference, types[v.type], v.causality, v.unit, v.start, v.min, v.max)
                  for v in fmu2.md.modelVariables]  # the plant's: with its model-exchange states, der(...)
    variables3 = {v.name: (v.name, v.valueReference, v.type, v.causality, v.unit, v.start, v.min, v.max)
                  for v in fmu3.md.modelVariables}
    assert all(variables3[row[0]][:5] == row[:5] for row in variables2)
    assert all(float(variables3[row[0]][5] or 0) == float(row[5] or 0) for row in variables2)
    extra = set(variables3) - {row[0] for row in variables2}
    clocked = name == "controller_clocked_fmu"
    assert extra == ({"time", "sample", "sample_period", "sample_shift", "qd_filtered", "qdd_filtered"}
                     if clocked else {"time"})
    assert fmu3.md.coSimulation.hasEventMode == clocked


def test_the_clocked_controller_declares_its_clock_and_clocked_variables(controller_clocked_fmu):
    md = controller_clocked_fmu.md
    by_name = {v.name: v for v in md.modelVariables}
    clock = by_name["sample"]
    assert (clock.type, clock.causality, clock.intervalVariability) == ("Clock", "input", "fixed")
    root = ElementTree.fromstring(zipfile.ZipFile(controller_clocked_fmu.path).read("modelDescription.xml"))
    element = root.find("ModelVariables/Clock")  # FMPy does not read the interval and shift: the XML does
    assert (float(element.get("intervalDecimal")), float(element.get("shiftDecimal"))) == (0.001, 0.0)
    clocked = {name for name, v in by_name.items() if v.clocks}
    assert clocked == {"q_des", "qd_des", "q", "qd", "tau", "qd_filtered", "qdd_filtered"}
    assert all(v.clocks == [clock] and v.variability == "discrete" for v in by_name.values() if v.clocks)
    assert by_name["sample_period"].start == "0.001" and by_name["sample_period"].variability == "fixed"
    structure = root.find("ModelStructure")
    assert [e.get("valueReference") for e in structure.iter("ClockedState")] == \
        [str(by_name["qd_filtered"].valueReference), str(by_name["qdd_filtered"].valueReference)]
    output = structure.find("Output")  # at a tick tau depends on the clocked inputs of that instant
    assert output.get("dependencies").split() == [str(by_name[n].valueReference) for n in ("q_des", "qd_des", "q", "qd")]
    assert structure.find("InitialUnknown") is None  # the clocked output is no initial unknown


@pytest.mark.parametrize("name", TWINS)
def test_the_sources_compile_alone_as_the_build_description_says(request, name, tmp_path):
    fmu = request.getfixturevalue(name)
    with zipfile.ZipFile(fmu.path) as archive:
        archive.extractall(tmp_path, [n for n in archive.namelist() if n.startswith("sources/")])
    sources = tmp_path / "sources"
    description = ElementTree.parse(sources / "buildDescription.xml").getroot()
    config = description.find("BuildConfiguration")
    assert config.get("modelIdentifier") == fmu.md.coSimulation.modelIdentifier
    files = [sources / f.get("name") for f in config.iter("SourceFile")]
    includes = [sources / d.get("name") for d in config.iter("IncludeDirectory")]
    assert sorted(f.name for f in files) == ["fmi3_functions.c", "model.c"] + (
        ["python_random.c"] if name == "plant_fmi3_fmu" else [])
    library = tmp_path / "model.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-fvisibility=hidden", "-std=c11", "-ffp-contract=off",
                    *[f"-I{d}" for d in includes], "-o", str(library), *map(str, files), "-lm"],
                   check=True, capture_output=True)
    assert exported_symbols(library) == FMI3_FUNCTIONS


def exported_symbols(library: Path) -> set[str]:
    """The names a Linux shared library exports (nm -D --defined-only)."""
    nm = subprocess.run(["nm", "-D", "--defined-only", str(library)], capture_output=True, text=True, check=True)
    return {line.split()[-1] for line in nm.stdout.splitlines() if line.split()[-2:-1] == ["T"]}


@pytest.mark.parametrize("name", TWINS)
def test_the_linux64_binary_exports_every_fmi3_function(request, name):
    fmu = request.getfixturevalue(name)
    identifier = fmu.md.coSimulation.modelIdentifier
    assert exported_symbols(Path(fmu.unzipped) / "binaries" / "x86_64-linux" / f"{identifier}.so") == FMI3_FUNCTIONS


@pytest.mark.wine
@pytest.mark.skipif(shutil.which(MINGW) is None, reason=f"{MINGW} (gcc-mingw-w64-x86-64) not installed")
@pytest.mark.parametrize("name", TWINS)
def test_the_win64_dll_exports_every_fmi3_function_and_imports_only_windows(request, name):
    fmu = request.getfixturevalue(name)
    dll = Path(fmu.unzipped) / "binaries" / "x86_64-windows" / f"{fmu.md.coSimulation.modelIdentifier}.dll"
    pe = read_pe(dll)
    assert pe.is_pe32_plus_x86_64_dll
    assert set(pe.exports) == FMI3_FUNCTIONS
    assert {name.lower() for name in pe.imports} <= {"kernel32.dll", "msvcrt.dll"} or \
        all(n.lower().startswith("api-ms-win-") or n.lower() in ("kernel32.dll", "msvcrt.dll") for n in pe.imports)


def test_the_export_check_sees_an_fmi2_binary(controller_native_fmu):
    """Must fail: the FMI 2.0 twin's library exports no FMI 3.0 function."""
    identifier = controller_native_fmu.md.coSimulation.modelIdentifier
    symbols = exported_symbols(Path(controller_native_fmu.unzipped) / "binaries" / "linux64" / f"{identifier}.so")
    assert symbols and not symbols & FMI3_FUNCTIONS


def test_two_builds_of_the_same_sources_give_the_same_file(controller_fmu, tmp_path):
    """Reproducible as the FMI 2.0 twins: the instantiation token is a hash of the content, zip times are fixed."""
    from cosim.fmus.native_fmi3 import build_fmi3_fmu
    from cosim.fmus.source_trees import FMU_SRC

    model = FMU_SRC / "native" / "PHDController"
    first = build_fmi3_fmu(controller_fmu.path, model, "PHDController_clocked", tmp_path / "a", "clocked")
    second = build_fmi3_fmu(controller_fmu.path, model, "PHDController_clocked", tmp_path / "b", "clocked")
    assert first.read_bytes() == second.read_bytes()
    plain = build_fmi3_fmu(controller_fmu.path, model, "PHDController_clocked", tmp_path / "c", "plain")
    assert read_token(plain) != read_token(first)  # must differ: the kind is part of the content


def read_token(path: Path) -> str:
    root = ElementTree.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    return root.get("instantiationToken")


def test_an_unknown_kind_is_refused_by_name(controller_fmu, tmp_path):
    from cosim.fmus.native_fmi3 import build_fmi3_fmu

    with pytest.raises(ValueError, match="kind = 'scheduled' is not allowed; it must be one of plain, clocked"):
        build_fmi3_fmu(controller_fmu.path, COMMON, "X", tmp_path, "scheduled")
