"""What a result file records about its run: FMUs (GUIDs), start values, algorithm, grid and package versions."""
from __future__ import annotations

import platform
import sys

from cosim.master.execution import SimulationConfig
from cosim.master.fmi.files import open_fmu
from cosim.master.system import System


def _version(package: str) -> str | None:
    """The installed version of `package`: its module's __version__ when the run loaded it (fmpy, numpy and
    pythonfmu set it to their distribution's version), else from the installed distribution (importlib.metadata,
    which scans every folder of sys.path: about 10 ms a package)."""
    loaded = sys.modules.get(package.replace("-", "_"))
    if package != "phd-cosim" and isinstance(getattr(loaded, "__version__", None), str):
        return loaded.__version__
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(package)
    except PackageNotFoundError:
        return None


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
