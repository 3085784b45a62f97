"""What a result file records about its run: FMUs (GUIDs), start values, algorithm, grid and package versions."""
from __future__ import annotations

import platform
import sys

from cosim.master.execution import SimulationConfig
from cosim.master.fmi.files import open_fmu
from cosim.master.system import System


def _version(package: str) -> str | None:
    """The installed version of `package`, found at the least cost: its module's __version__ when the run loaded it
    (fmpy, numpy and pythonfmu set it to their distribution's version; this package's is its pyproject.toml's,
    tests/project keeps them equal); else the version in the name of the one `<name>-<version>.dist-info` folder
    beside the module (the wheel layout); else from importlib.metadata (importing it takes about 15 ms: email,
    calendar, zipfile)."""
    module = "cosim" if package == "phd-cosim" else package.replace("-", "_")
    loaded = sys.modules.get(module)
    if isinstance(getattr(loaded, "__version__", None), str):
        return loaded.__version__
    found = _dist_info_version(package, module)
    if found:
        return found
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(package)
    except PackageNotFoundError:
        return None


def _dist_info_version(package: str, module: str) -> str | None:
    """The version in the name of the single `<name>-<version>.dist-info` folder beside `module`'s package folder
    (names compared as the wheel spec normalizes them: runs of -_. as _, any case); None when there is not exactly
    one."""
    import importlib.util
    import os
    import re

    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return None
    places = list(spec.submodule_search_locations or []) if spec else []
    if not places and spec is not None and spec.origin:
        places = [spec.origin]
    if len(places) != 1:
        return None
    folder = os.path.dirname(os.path.abspath(places[0]))
    def normalized(name: str) -> str:
        return re.sub(r"[-_.]+", "_", name).lower()

    try:
        stems = [n[:-len(".dist-info")] for n in os.listdir(folder) if n.endswith(".dist-info")]
    except OSError:
        return None
    versions = [version for name, _, version in (stem.partition("-") for stem in stems)
                if version and normalized(name) == normalized(package)]
    return versions[0] if len(versions) == 1 else None


def run_metadata(system: System, config: SimulationConfig) -> dict:
    components = {}
    for c in system.components:
        md, _ = open_fmu(c.name, c.fmu)
        components[c.name] = {"fmu": c.fmu.name, "model": md.modelName, "guid": md.guid,
                              "start_values": dict(c.start_values), "step_multiple": c.step_multiple}
    return {
        "components": components,
        "connections": [[c.source, c.target, c.gain, c.offset] for c in system.connections],
        "signals": sorted(system.signals),
        "algorithm": config.algorithm, "start_time": config.start_time, "stop_time": config.stop_time,
        "step": config.step, "record_every": config.record_every,
        "versions": {"python": platform.python_version(),
                     **{p: _version(p) for p in ("phd-cosim", "fmpy", "pythonfmu", "numpy")}},
    }
