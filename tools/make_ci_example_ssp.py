"""Write examples/ci/my_loop.ssp: examples/ci/system.yaml with this project's PHDController.fmu and, as "your
plant", its ArmPlant.fmu, made the way docs/ci.md tells a user to (`phd-cosim ssp system.yaml --out ...`).
Run it after changing the FMUs' sources: tests/checks/test_ci_recipe_from_an_empty_folder.py fails while the
shipped SSP holds other FMUs than a fresh build.

    python tools/make_ci_example_ssp.py [--out examples/ci/my_loop.ssp]
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "examples" / "ci"


def make(out: Path) -> Path:
    """Build the FMUs into a fresh folder laid out as system.yaml expects, and write the SSP to `out`."""
    from cosim.fmus.build import build_controller
    from cosim.fmus.plant_build import build_plant

    with tempfile.TemporaryDirectory(prefix="phd_cosim_ci_example_") as folder:
        folder = Path(folder)
        build_controller(folder / "fmus")
        shutil.copyfile(build_plant(folder / "build"), folder / "MyPlant.fmu")
        shutil.copyfile(CI / "system.yaml", folder / "system.yaml")
        subprocess.run([sys.executable, "-m", "cosim.cli", "ssp", "system.yaml", "--out", "my_loop.ssp"],
                       cwd=folder, check=True, env={"PYTHONPATH": str(ROOT), **__import__("os").environ})
        shutil.copyfile(folder / "my_loop.ssp", out)
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=CI / "my_loop.ssp")
    sys.path.insert(0, str(ROOT))
    print(make(parser.parse_args().out))
