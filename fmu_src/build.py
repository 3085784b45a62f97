"""Build the project's pythonfmu FMUs: `build_fmu` is generic, `build_controller` writes PHDController.fmu."""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path
from typing import Mapping, Sequence

HERE = Path(__file__).resolve().parent
PLUMBING = HERE / "fmi2_plumbing.py"


def build_fmu(script: Path, project_files: Sequence[Path], out_dir: str | os.PathLike,
              private: Mapping[Path, str] | None = None) -> Path:
    """Package `script` (one Fmi2Slave subclass) and the stdlib-only modules it imports as an FMI 2.0 CS FMU.

    `private` maps shared source files to the module names they get inside this FMU: FMUs loaded into one Python
    process share `sys.modules`, so a module that several FMUs bundle (the FMI plumbing) needs a name per model,
    or the first FMU's copy would serve all of them. The FMU can save and restore its whole state and declares
    needsExecutionTool = false (it runs on the host's own Python); returns the path of `<modelIdentifier>.fmu`.

    The FMU is built in a temporary folder and then renamed into `out_dir` (cosim.output_files.atomic_path), so
    concurrent builds into one folder, or a build that is killed, never leave a truncated or mixed FMU there.
    """
    from pythonfmu import FmuBuilder  # build-time only

    from cosim.output_files import atomic_path
    from cosim.temporary_folders import temporary_folder

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with temporary_folder("build") as staging:
        files = [Path(f) for f in project_files]
        for source, module in (private or {}).items():
            files.append(Path(shutil.copy(source, Path(staging) / f"{module}.py")))
        folders = list(dict.fromkeys(str(f.parent) for f in files))
        sys.path[:0] = folders  # pythonfmu imports the script before copying the files it imports
        try:
            built = Path(FmuBuilder.build_FMU(
                script, dest=Path(staging) / "out", project_files=files,
                needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True))
        finally:
            for folder in folders:
                sys.path.remove(folder)
        with atomic_path(out / built.name) as temporary:
            shutil.copyfile(built, temporary)
        return out / built.name


def build_controller(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write `out_dir/PHDController.fmu` and return its path."""
    return build_fmu(HERE / "phd_controller.py", [HERE / "phd_law.py"], out_dir,
                     private={PLUMBING: "PHDController_fmi2_plumbing"})


def build_signal_source(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write `out_dir/SignalSource.fmu` (cosim/signals.py's signals on output y) and return its path."""
    return build_fmu(HERE / "signal_source.py", [], out_dir,
                     private={PLUMBING: "SignalSource_fmi2_plumbing",
                              HERE.parent / "cosim" / "signals.py": "SignalSource_signals"})
