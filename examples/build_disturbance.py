"""Build examples/load_disturbance.py into LoadDisturbance.fmu: `python examples/build_disturbance.py [OUT]`
(default OUT: build/fmu, where `phd-cosim build` puts the controller and the plant)."""
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from cosim.fmus.build import build_fmu  # noqa: E402


def build_disturbance(out_dir="build/fmu") -> Path:
    return build_fmu(HERE / "load_disturbance.py", [], out_dir)


if __name__ == "__main__":
    print(build_disturbance(sys.argv[1] if len(sys.argv) > 1 else "build/fmu"))
