"""The package versions a result file records are the installed distributions' versions (importlib.metadata's
answer, the independent reference), though found without importing importlib.metadata where a module's
__version__ or the wheel's `<name>-<version>.dist-info` folder says it; an ambiguous folder is not guessed from."""
from __future__ import annotations

import sys
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest

from cosim.formats import metadata

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("package", ["fmpy", "numpy", "pythonfmu"])
def test_each_version_is_importlib_metadatas(package, monkeypatch):
    assert metadata._version(package) == version(package)
    monkeypatch.delitem(sys.modules, package, raising=False)  # not loaded by the run: from its dist-info folder
    # (the installed one: a pythonfmu FMU run earlier in this process put its own copy of pythonfmu on sys.path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if "site-packages" in p])
    assert metadata._dist_info_version(package, package) == version(package)
    assert metadata._version(package) == version(package)


def test_this_source_tree_records_its_own_version():  # cosim.__version__, kept equal by tests/project
    assert metadata._version("phd-cosim") == tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_one_dist_info_folder_gives_the_version_and_two_give_none(tmp_path, monkeypatch):
    (tmp_path / "toy_pkg").mkdir()
    (tmp_path / "toy_pkg" / "__init__.py").write_text("")
    (tmp_path / "Toy.Pkg-1.2.3.dist-info").mkdir()
    monkeypatch.syspath_prepend(str(tmp_path))
    assert metadata._dist_info_version("toy-pkg", "toy_pkg") == "1.2.3"
    (tmp_path / "toy_pkg-9.9.dist-info").mkdir()  # a stale second one: which is installed is not guessed
    assert metadata._dist_info_version("toy-pkg", "toy_pkg") is None
    assert metadata._dist_info_version("absent-pkg", "absent_pkg") is None
