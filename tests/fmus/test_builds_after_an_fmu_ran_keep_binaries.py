"""A pythonfmu FMU that ran in the process puts its bundled copy of pythonfmu (without binaries) first on sys.path;
building the project's FMUs afterwards must still copy the installed package's binaries into them."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pythonfmu

SCRIPT = """
import sys
sys.path.insert(0, {resources!r})   # what fmi2Instantiate of a pythonfmu FMU does
import pythonfmu
assert pythonfmu.__file__.startswith({resources!r}), pythonfmu.__file__
from cosim.fmus.build import build_controller
print(build_controller({out!r}))
"""


def _bundled_copy(folder: Path) -> Path:
    """pythonfmu's modules as an FMU's resources folder holds them: the .py files, no resources/binaries."""
    package = folder / "pythonfmu"
    package.mkdir(parents=True)
    for module in Path(pythonfmu.__file__).parent.glob("*.py"):
        shutil.copy(module, package / module.name)
    return folder


def test_controller_built_after_an_fmu_ran_has_its_binaries(tmp_path):
    resources = _bundled_copy(tmp_path / "resources")
    done = subprocess.run([sys.executable, "-c", SCRIPT.format(resources=str(resources), out=str(tmp_path / "out"))],
                          capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(done.stdout.strip().splitlines()[-1]) as fmu:
        binaries = [n for n in fmu.namelist() if n.startswith("binaries/linux64/") and not n.endswith("/")]
    assert binaries, "the FMU was built without a linux64 binary"


def test_the_bundled_copy_alone_has_no_binaries(tmp_path):
    """The case above could pass vacuously if the copy had binaries: it must not."""
    resources = _bundled_copy(tmp_path / "resources")
    assert not (resources / "pythonfmu" / "resources" / "binaries").exists()
