"""Build the project's pythonfmu FMUs: `build_fmu` is generic, `build_controller` writes PHDController.fmu."""
from __future__ import annotations

import ast
import os
import shutil
import sys
from pathlib import Path
from typing import Mapping, Sequence

from cosim.fmus.source_trees import FMU_SRC, SIGNALS_MODULE
from cosim.platform.tool_files import atomic_path, temporary_folder

PLUMBING = FMU_SRC / "fmi2_plumbing.py"


def build_fmu(script: Path, project_files: Sequence[Path], out_dir: str | os.PathLike,
              private: Mapping[Path, str] | None = None) -> Path:
    """Package `script` (one Fmi2Slave subclass) and the stdlib-only modules it imports as an FMI 2.0 CS FMU.

    `private` maps shared source files to the module names they get inside this FMU: FMUs loaded into one Python
    process share `sys.modules`, so a module that several FMUs bundle (the FMI plumbing) needs a name per model,
    or the first FMU's copy would serve all of them. The FMU can save and restore its whole state and declares
    needsExecutionTool = false (it runs on the host's own Python); returns the path of `<modelIdentifier>.fmu`.

    The FMU is built in a temporary folder and then renamed into `out_dir` (cosim.platform.tool_files.atomic_path), so
    concurrent builds into one folder, or a build that is killed, never leave a truncated or mixed FMU there.

    The script is bundled as `<stem>_slave.py` under a thin entry module `<stem>.py` (thin_entry_module): then
    pythonfmu 0.7.0's fmi2Instantiate, which runs the entry module's source again per instance, leaks about 0.5 kB
    per instance instead of a copy of the slave class (about 29 kB).
    """
    FmuBuilder = installed_builder()

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with temporary_folder("build") as staging:
        script, slave = thin_entry_module(Path(script), Path(staging))
        files = [slave] + [Path(f) for f in project_files]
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


ENTRY = '''"""pythonfmu's entry module of this FMU; the slave is defined in {slave}.py.

pythonfmu 0.7.0's fmi2Instantiate executes this file again for every instance and keeps whatever classes it
defines; importing the class defines none. It also releases one reference to this module's globals per instance,
which the line after the import gives back (without it the dictionary is freed after a few instances).
"""
from {slave} import {classes}

globals().setdefault("_REFERENCES_PER_INSTANCE", []).append(globals())
'''


def thin_entry_module(script: Path, staging: Path) -> tuple[Path, Path]:
    """(entry module, slave module) in `staging`: the script copied as `<stem>_slave.py` and an entry module
    `<stem>.py` that imports its top-level classes (see ENTRY), so that creating an instance leaks no class."""
    classes = [node.name for node in ast.parse(script.read_text()).body if isinstance(node, ast.ClassDef)]
    if not classes:
        raise ValueError(f"{script} defines no class; an FMU script must define its Fmi2Slave subclass")
    slave = Path(shutil.copy(script, staging / f"{script.stem}_slave.py"))
    entry = staging / "entry" / script.name
    entry.parent.mkdir()
    entry.write_text(ENTRY.format(slave=slave.stem, classes=", ".join(classes)))
    return entry, slave


def build_controller(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write `out_dir/PHDController.fmu` and return its path."""
    return build_fmu(FMU_SRC / "phd_controller.py", [FMU_SRC / "phd_law.py"], out_dir,
                     private={PLUMBING: "PHDController_fmi2_plumbing"})


def build_signal_source(out_dir: str | os.PathLike = "build/fmu") -> Path:
    """Write `out_dir/SignalSource.fmu` (cosim.master.signals' signals on output y) and return its path."""
    return build_fmu(FMU_SRC / "signal_source.py", [], out_dir,
                     private={PLUMBING: "SignalSource_fmi2_plumbing",
                              SIGNALS_MODULE: "SignalSource_signals"})


def installed_builder():
    """pythonfmu's FmuBuilder, copying binaries from the installed package. A pythonfmu FMU that ran in this process
    puts the copy of pythonfmu in its resources folder (no binaries in it) first on sys.path; if that copy is the
    one imported, the builder would write FMUs without binaries. Build-time only import."""
    import importlib.metadata

    from pythonfmu import builder

    if not (builder.HERE / "resources" / "binaries").is_dir():
        installed = Path(importlib.metadata.distribution("pythonfmu").locate_file("pythonfmu"))
        if not (installed / "resources" / "binaries").is_dir():
            raise RuntimeError(f"pythonfmu at {installed} has no resources/binaries folder; reinstall pythonfmu")
        builder.HERE = installed  # the module-level folder its binaries and helper modules are copied from
    return builder.FmuBuilder
