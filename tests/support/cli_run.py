"""Run `phd-cosim` as a user does (a subprocess, this worktree's code), and build FMUs the way third parties do."""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path


def cli(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


PLAIN_INTEGRATOR = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PlainIntegrator(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.gain, self.x = 0.0, 1.0, 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("x", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.x += self.gain * self.u * step_size
        return True
'''


def build_plain_integrator(folder: Path) -> Path:
    """x' = gain*u (explicit Euler in doStep), built with plain `pythonfmu build`: no units, no dependencies, no
    default experiment, no guards."""
    script = folder / "plain_integrator.py"
    script.write_text(textwrap.dedent(PLAIN_INTEGRATOR))
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(folder)], check=True,
                   capture_output=True)
    return folder / "PlainIntegrator.fmu"


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def make_project(root: Path, controller_fmu: Path, plant_fmu: Path) -> Path:
    """A folder laid out like the repository after `phd-cosim build` and `python examples/build_disturbance.py`:
    examples/ and build/fmu/ with the three FMUs."""
    import shutil

    shutil.copytree(EXAMPLES, root / "examples", ignore=shutil.ignore_patterns("__pycache__"))
    fmus = root / "build" / "fmu"
    fmus.mkdir(parents=True)
    shutil.copy(controller_fmu, fmus)
    shutil.copy(plant_fmu, fmus)
    subprocess.run([sys.executable, str(EXAMPLES / "build_disturbance.py"), str(fmus)], check=True,
                   capture_output=True)
    return root


FMPY_RUN = '''
import json, sys
import numpy as np
from fmpy import simulate_fmu
args = json.loads(sys.argv[1])
signals = np.load(args.pop("input"), allow_pickle=False) if args.get("input") else None
args.pop("input", None)
result = simulate_fmu(args.pop("fmu"), input=signals, **args)
np.save(sys.argv[2], np.asarray(result), allow_pickle=False)
'''


def fmpy_simulate(fmu, folder: Path, input=None, **kwargs):
    """`fmpy.simulate_fmu(fmu, input=..., **kwargs)` in its own process (as a user's fmpy run is: no FMU of the
    test process shares its interpreter), returned as the structured array it produced."""
    import json

    import numpy as np

    args = {"fmu": str(fmu), **kwargs}
    if input is not None:
        np.save(folder / "fmpy_input.npy", input, allow_pickle=False)
        args["input"] = str(folder / "fmpy_input.npy")
    out = folder / "fmpy_result.npy"
    subprocess.run([sys.executable, "-c", FMPY_RUN, json.dumps(args), str(out)], check=True, capture_output=True)
    return np.load(out, allow_pickle=False)
