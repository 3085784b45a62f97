"""examples/me_plant_loop.yaml runs as shipped after `phd-cosim build --native` (its comment's step), in a copy of
the folder laid out as in the repository, and its plant (integrated by the master, dopri5 rtol 1e-8) follows the
same loop with the co-simulation plant (the FMU's other interface) within 1e-6 rad over its 2 s."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
pytestmark = pytest.mark.timeout(300)


def cli(*argv, cwd):
    done = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, argv)], cwd=cwd, capture_output=True,
                          text=True, timeout=280, env=ENV)
    assert done.returncode == 0, (argv, done.stdout[-2000:], done.stderr[-2000:])
    return done


def test_the_me_plant_loop_runs_as_shipped_and_follows_the_cs_plant(tmp_path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    cli("build", "--native", cwd=tmp_path)
    cli("simulate", "examples/me_plant_loop.yaml", "--out", "me.csv", "--quiet", cwd=tmp_path)
    text = (tmp_path / "examples" / "me_plant_loop.yaml").read_text().replace("interface: model-exchange",
                                                                            "interface: co-simulation")
    (tmp_path / "examples" / "cs_plant_loop.yaml").write_text(text)
    cli("simulate", "examples/cs_plant_loop.yaml", "--out", "cs.csv", "--quiet", cwd=tmp_path)
    me, cs = (np.genfromtxt(tmp_path / f, delimiter=",", names=True, deletechars="") for f in ("me.csv", "cs.csv"))
    assert len(me) == len(cs) == 2001
    assert abs(me["plant.q"][-1] - 1.0) < 0.02 and me["plant.q"].max() > 1.0  # PD (30, 1.83): underdamped, settled
    assert np.max(np.abs(me["plant.q"] - cs["plant.q"])) < 1e-6
