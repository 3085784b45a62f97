"""The FMI 3.0 ModelExchange interface of both binaries of ArmPlant_fmi3.fmu, driven by a C host with the shared
fixed-step RK4 (tests/support/native_host/fmi3_me_host.c, the FMI 3.0 port of the FMI 2.0 ME plant's host, with an
FMU state serialized and set back halfway): the x86_64-linux binary gives the CS plant's outputs bit for bit (as the
FMI 2.0 ME plant does in tests/models/test_plant_model_exchange_binaries.py), the x86_64-windows DLL (mingw, under
wine) the linux binary's, and valgrind finds no memory error and no leak in the linux run."""
from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from plants.ArmPlant.arm_dynamics import PlantParams
from tests.models.model_exchange_host import OUTPUTS, cs_run
from tests.models.test_plant_model_exchange_binaries import PARAMS, commands
from tests.support.fmi3_fixtures import plant_fmi3_fmu  # noqa: F401
from tests.support.win64_host import MINGW, script, wine

pytestmark = pytest.mark.gcc
HOST = Path(__file__).resolve().parents[1] / "support" / "native_host" / "fmi3_me_host.c"
H = 1e-3
FOLDERS = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}


def run_host(fmu, folder: Path, platform: str, prefix: tuple = ()) -> np.ndarray:
    folder.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu.path) as archive:
        archive.extractall(folder / "fmu")
    include = folder / "fmu" / "sources"
    compiler, out, flags = (("gcc", folder / "me_host", ["-ldl", "-lm"]) if platform == "linux64" else
                            (MINGW, folder / "me_host.exe", ["-static-libgcc"]))
    subprocess.run([compiler, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(include), "-o", str(out),
                    str(HOST), *flags], check=True, capture_output=True, text=True)
    vr = fmu.vr
    parameters = [(1 if fmu.type[n] == "Int32" else 0, vr[n], float(v)) for n, v in PARAMS.items()]
    (folder / "script.bin").write_bytes(script(parameters, [vr["tau_cmd"]], [vr[n] for n in OUTPUTS], H,
                                               commands().reshape(-1, 1)))
    suffix = ".dll" if platform == "win64" else ".so"
    library = folder / "fmu" / "binaries" / FOLDERS[platform] / (fmu.md.modelExchange.modelIdentifier + suffix)
    result = folder / f"out_{platform}.bin"
    command = [*prefix, str(out), str(library), fmu.md.guid, str(folder / "script.bin"), str(result),
               repr(PlantParams(**PARAMS).max_substep)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "WINEDEBUG": "-all"})
    assert done.returncode == 0, done.stderr
    return np.fromfile(result, "<f8").reshape(-1, len(OUTPUTS))


def test_the_linux_binary_under_the_c_rk4_host_equals_the_cs_plant(plant_fmi3_fmu, plant_native_fmu, tmp_path):
    me = run_host(plant_fmi3_fmu, tmp_path, "linux64")
    cs = cs_run(plant_native_fmu, PARAMS, [float(u) for u in commands()], H)  # the FMI 2.0 CS plant
    assert me.shape == cs.shape and me.tobytes() == cs.tobytes()
    assert np.ptp(cs[:, 0]) > 1e-2


@pytest.mark.wine
@pytest.mark.skipif(shutil.which(MINGW) is None or wine() is None, reason="needs mingw-w64 and wine64")
def test_the_win64_dll_gives_the_linux_outputs(plant_fmi3_fmu, tmp_path):
    linux = run_host(plant_fmi3_fmu, tmp_path / "linux", "linux64")
    windows = run_host(plant_fmi3_fmu, tmp_path / "win", "win64", prefix=(wine(),))
    assert windows.tobytes() == linux.tobytes()


@pytest.mark.valgrind
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed (tools/test.sh installs it)")
def test_valgrind_finds_no_memory_error_or_leak_in_the_me_interface(plant_fmi3_fmu, tmp_path):
    log = tmp_path / "valgrind.txt"
    me = run_host(plant_fmi3_fmu, tmp_path, "linux64",
                  prefix=("valgrind", "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
                          f"--log-file={log}"))
    text = log.read_text()
    assert "ERROR SUMMARY: 0 errors" in text, text
    assert len(me) == len(commands()) + 1
