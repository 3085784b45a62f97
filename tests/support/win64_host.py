"""Drive one binary of a native FMU with tests/support/native_host/fmi2_host.c, compiled for its platform: linux64
natively, win64 with mingw and run under wine. Both get the same script, so their outputs can be compared."""
from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np

HOST_SOURCE = Path(__file__).resolve().parent / "native_host" / "fmi2_host.c"
MINGW = "x86_64-w64-mingw32-gcc"


def wine() -> str | None:
    """The wine64 loader (Debian's wine64 package puts it in /usr/lib/wine, off PATH), or None."""
    for candidate in ("wine64", "wine", "/usr/lib/wine/wine64"):
        found = shutil.which(candidate)
        if found:
            return found
    return None


def compile_hosts(fmu: Path, folder: Path) -> dict[str, Path]:
    """{'linux64': host, 'win64': host.exe} compiled against the FMU's own FMI headers."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder / "fmu")
    include = folder / "fmu" / "sources"
    linux, windows = folder / "fmi2_host", folder / "fmi2_host.exe"
    for command in (["gcc", "-std=c11", "-O2", "-Wall", "-Werror", "-I", str(include), "-o", str(linux),
                     str(HOST_SOURCE), "-ldl"],
                    [MINGW, "-std=c11", "-O2", "-Wall", "-Werror", "-static-libgcc", "-I", str(include), "-o",
                     str(windows), str(HOST_SOURCE)]):
        subprocess.run(command, check=True, capture_output=True, text=True)
    return {"linux64": linux, "win64": windows}


def script(parameters: list[tuple[int, int, float]], inputs: list[int], outputs: list[int], h: float,
           rows: np.ndarray) -> bytes:
    """The host's input: parameters (kind 0 real / 1 integer, value reference, value), the input and output value
    references, the step h [s] and one row of inputs per step."""
    head = [len(parameters), *[x for p in parameters for x in p], len(inputs), *inputs, len(outputs), *outputs, h,
            len(rows)]
    return np.concatenate([np.array(head, "<f8"), np.asarray(rows, "<f8").ravel()]).tobytes()


def run_binary(platform: str, hosts: dict, fmu_folder: Path, identifier: str, guid: str, data: bytes,
               folder: Path, n_outputs: int) -> np.ndarray:
    """The outputs (steps x n_outputs) of the FMU's `platform` binary for the script `data`."""
    suffix = ".dll" if platform == "win64" else ".so"
    library = fmu_folder / "binaries" / platform / (identifier + suffix)
    (folder / "script.bin").write_bytes(data)
    result = folder / f"out_{platform}.bin"
    command = [str(hosts[platform]), str(library), guid, str(folder / "script.bin"), str(result)]
    if platform == "win64":
        command = [wine(), *command]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300,
                          env={"WINEDEBUG": "-all", **__import__("os").environ})
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} exited {done.returncode}: {done.stderr}")
    return np.fromfile(result, "<f8").reshape(-1, n_outputs)
