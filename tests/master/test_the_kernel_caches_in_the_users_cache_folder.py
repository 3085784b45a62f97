"""numba keeps the compiled kernel's cache files in the user's cache folder ($XDG_CACHE_HOME/phd-cosim/numba, else
~/.cache/phd-cosim/numba), not beside the installed package; a NUMBA_CACHE_DIR the user set is numba's and is
honoured; a folder that is not the user's alone (another may write to it) is not used (numba's own default then,
beside the package), and a user's own numba functions in the same process keep numba's default. Each case in a
fresh interpreter with a temporary HOME, read from the kernel's numba cache object (no compilation needed)."""
from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.master.compiled_loop import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="needs numba")
ROOT = Path(__file__).resolve().parents[2]
SCRIPT = """
import json, os
from cosim.master import compiled_kernel
from cosim.sweep import metrics_kernel
from numba import njit


@njit(cache=True)
def users_own(x):
    return x + 1


print(json.dumps({"kernel": compiled_kernel.run_chunk._cache.cache_path, "users": users_own._cache.cache_path,
                  "metrics": metrics_kernel.one_pass._cache.cache_path}))
"""


def cache_paths(home: Path, **env) -> dict:
    environment = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    environment.update(HOME=str(home), PYTHONPATH=str(ROOT), **env)
    script = home / "users_script.py"  # numba caches functions of files only
    script.write_text(SCRIPT)
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=environment,
                          cwd=home, timeout=240)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def under(path: str, folder: Path) -> bool:
    return Path(path).resolve().is_relative_to(folder.resolve())


def test_the_kernel_cache_is_in_xdg_cache_home(tmp_path):
    paths = cache_paths(tmp_path, XDG_CACHE_HOME=str(tmp_path / "xdg"))
    folder = tmp_path / "xdg" / "phd-cosim" / "numba"
    assert under(paths["kernel"], folder) and under(paths["metrics"], folder)  # the sweep's metrics pass too
    assert stat.S_IMODE(os.stat(folder).st_mode) == 0o700 and stat.S_IMODE(os.stat(folder.parent).st_mode) == 0o700
    assert under(paths["users"], tmp_path / "__pycache__")  # the user's own function: numba's default place


def test_without_xdg_cache_home_it_is_in_the_home_cache(tmp_path):
    assert under(cache_paths(tmp_path)["kernel"], tmp_path / ".cache" / "phd-cosim" / "numba")
    # a relative XDG_CACHE_HOME is ignored (XDG spec)
    assert under(cache_paths(tmp_path, XDG_CACHE_HOME="relative")["kernel"], tmp_path / ".cache" / "phd-cosim")


def test_a_numba_cache_dir_the_user_set_is_honoured(tmp_path):
    paths = cache_paths(tmp_path, XDG_CACHE_HOME=str(tmp_path / "xdg"), NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert under(paths["kernel"], tmp_path / "mine") and under(paths["users"], tmp_path / "mine")
    assert not (tmp_path / "xdg" / "phd-cosim").exists()


@pytest.mark.parametrize("problem", ["writable by others", "a symbolic link"])
def test_a_folder_others_could_write_is_not_used(problem, tmp_path):
    xdg = tmp_path / "xdg"
    xdg.mkdir()
    if problem == "writable by others":
        (xdg / "phd-cosim").mkdir()
        os.chmod(xdg / "phd-cosim", 0o777)
    else:
        (tmp_path / "elsewhere").mkdir(mode=0o700)
        (xdg / "phd-cosim").symlink_to(tmp_path / "elsewhere")
    kernel = cache_paths(tmp_path, XDG_CACHE_HOME=str(xdg))["kernel"]
    assert not under(kernel, xdg) and not under(kernel, tmp_path / "elsewhere")
    assert under(kernel, ROOT / "cosim" / "master")  # numba's default: beside the module
