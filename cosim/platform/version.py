"""This tool's version: of the source tree it runs from (its pyproject.toml) or of the installed package."""
from __future__ import annotations

from pathlib import Path


def package_version() -> str:
    """The version of this source tree (its pyproject.toml) or, installed, of the installed package."""
    import tomllib

    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    if pyproject.is_file():
        project = tomllib.loads(pyproject.read_text()).get("project", {})
        if project.get("name") == "phd-cosim":
            return project["version"]
    from importlib.metadata import PackageNotFoundError, version  # 15 ms to import: only when installed

    try:
        return version("phd-cosim")
    except PackageNotFoundError:
        return "unknown"
