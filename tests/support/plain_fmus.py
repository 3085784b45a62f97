"""Build third-party-style FMUs inside a test: a script written to a folder and packaged with plain
`python -m pythonfmu build` (no dependency declarations, no guard against pythonfmu's exception bug), as a user of
pythonfmu would. Script names must be unique in the session (FMUs loaded into one process share sys.modules)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path


def build_plain_fmu(folder: Path, name: str, script: str, *project_files: Path, options=()) -> Path:
    """Write `script` as folder/`name`.py and build it; returns the path of the FMU (its class name + .fmu)."""
    folder.mkdir(parents=True, exist_ok=True)
    source = folder / f"{name}.py"
    source.write_text(textwrap.dedent(script))
    copies = [folder / Path(f).name for f in project_files]  # the builder imports the script, from its folder
    for original, copy in zip(project_files, copies):
        if Path(original).resolve() != copy.resolve():
            copy.write_bytes(Path(original).read_bytes())
    before = set(folder.glob("*.fmu"))
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", str(folder), *options,
                    *map(str, copies)], check=True, capture_output=True, cwd=folder,
                   env={**os.environ, "PYTHONPATH": os.pathsep.join([str(folder), os.environ.get("PYTHONPATH", "")])})
    built = sorted(set(folder.glob("*.fmu")) - before)
    assert len(built) == 1, built
    return built[0]
