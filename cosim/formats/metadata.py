"""What a result file records about its run: FMUs (GUIDs), start values, algorithm, grid and package versions."""
from __future__ import annotations

import platform
from importlib.metadata import PackageNotFoundError, version

from cosim.master.execution import SimulationConfig
from cosim.master.fmi.files import open_fmu
from cosim.master.system import System


def _version(package: str) -> str | None:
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
