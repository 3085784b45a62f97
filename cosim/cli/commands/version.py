"""`phd-cosim --version`: the package version and the standards it reads and writes."""
from __future__ import annotations

from pathlib import Path

FMI_VERSIONS = "FMI 2.0 co-simulation"  # FMUs this master runs
SSP_VERSIONS = "SSP 1.0"                 # what `ssp`/`export-ssp` write and `simulate` reads


def package_version() -> str:
    """The version of this source tree (its pyproject.toml) or, installed, of the installed package."""
    import tomllib
    from importlib.metadata import PackageNotFoundError, version

    pyproject = Path(__file__).resolve().parents[3] / "pyproject.toml"
    if pyproject.is_file():
        project = tomllib.loads(pyproject.read_text()).get("project", {})
        if project.get("name") == "phd-cosim":
            return project["version"]
    try:
        return version("phd-cosim")
    except PackageNotFoundError:
        return "unknown"


def version_text() -> str:
    return f"phd-cosim {package_version()} ({FMI_VERSIONS}; {SSP_VERSIONS})"
