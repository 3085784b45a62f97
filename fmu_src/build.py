"""Build the project's pythonfmu FMUs: `build_fmu` is generic, `build_controller` writes PHDController.fmu."""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Sequence

HERE = Path(__file__).resolve().parent
PLUMBING = HERE / "fmi2_plumbing.py"


def build_fmu(script: Path, project_files: Sequence[Path], out_dir: str | os.PathLike) -> Path:
    """Package `script` (one Fmi2Slave subclass) and the stdlib-only modules it imports as an FMI 2.0 CS FMU.

    The FMU can save and restore its whole state and declares needsExecutionTool = false (it runs on the
    host's own Python); returns the path of the written `<modelIdentifier>.fmu`.
    """
    from pythonfmu import FmuBuilder  # build-time only

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    folders = [str(Path(f).parent) for f in project_files if str(Path(f).parent) not in sys.path]
    sys.path[:0] = folders  # pythonfmu imports the script before copying the files it imports
    try:
        return Path(FmuBuilder.build_FMU(
            script, dest=out, project_files=list(project_files),
            needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True))
    finally:
        for folder in folders:
            sys.path.remove(folder)


def build_controller(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write `out_dir/PHDController.fmu` and return its path."""
    return build_fmu(HERE / "phd_controller.py", [PLUMBING, HERE / "phd_law.py"], out_dir)
