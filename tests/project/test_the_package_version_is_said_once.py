"""cosim.__version__ (what result files record as phd-cosim's version, cosim.formats.metadata) is the version of
pyproject.toml, which `phd-cosim --version` prints from a source tree and pip installs: they cannot drift apart."""
from __future__ import annotations

import tomllib
from pathlib import Path

import cosim
from cosim.formats.metadata import _version
from cosim.platform.version import package_version

ROOT = Path(__file__).resolve().parents[2]


def test_cosim_version_is_pyprojects():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert cosim.__version__ == declared == package_version() == _version("phd-cosim")
