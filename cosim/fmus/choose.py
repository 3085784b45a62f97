"""Which of the project's FMUs a run gets: the pythonfmu product or its C twins, built (or taken from the build
cache) into a folder."""
from __future__ import annotations

from pathlib import Path

from cosim.fmus.build import build_controller
from cosim.fmus.native_build import NativeBuildError, build_controller_native
from cosim.fmus.plant_build import build_plant, build_plant_native

FMU_KINDS = ("python", "native")
FILE_NAMES = {"native": ("PHDController_native.fmu", "ArmPlant_native.fmu"),
              "python": ("PHDController.fmu", "ArmPlant.fmu")}


def build_fmus(folder: Path, kind: str = "python") -> dict:
    """The controller and plant FMUs the scenarios run on: 'python' (pythonfmu, the product) or 'native' (their C
    twins, which give identical numbers; the master then runs its compiled loop)."""
    if kind == "native":
        return {"controller": str(build_controller_native(folder)), "plant": str(build_plant_native(folder))}
    return {"controller": str(build_controller(folder)), "plant": str(build_plant(folder))}


def loop_fmus(choice: str, fmu_dir: Path, python: dict | None = None, reuse: bool = False) -> dict:
    """The standard loop's {'controller', 'plant'} FMUs: `choice` 'native' (the C twins, built into fmu_dir with
    gcc), 'python' (the pythonfmu FMUs `python`, else built into fmu_dir) or 'auto' (native when they build).
    With `reuse` (--resume) the FMUs already in fmu_dir are taken: a rebuild differs in its zip timestamps."""
    for kind in ("native", "python") if choice == "auto" else (choice,):
        found = {"controller": fmu_dir / FILE_NAMES[kind][0], "plant": fmu_dir / FILE_NAMES[kind][1]}
        if reuse and all(p.is_file() for p in found.values()):
            return {k: str(v) for k, v in found.items()}
    if choice != "python":
        try:
            return build_fmus(fmu_dir, "native")
        except (NativeBuildError, OSError) as error:
            if choice == "native":
                raise ValueError(f"fmus: native: the C twins do not build here: {error}") from None
    if python:
        return dict(python)
    return build_fmus(fmu_dir)
