"""phd-cosim: co-simulation of the PHD impedance controller FMU with a 1-DOF arm plant FMU.

The public API: simulate("X.fmu" | "X.ssp" | "system.yaml" | System, stop_time=..., start_values={...}, ...) runs a
file or a System (settings optional: the file's experiment or the FMU's DefaultExperiment), simulate(system,
SimulationConfig(...)) as before; the result is a numpy structured array with a `time` column and its `units`,
drawn by plot_result(result); signals for unconnected inputs (Step, Sine, ...); SSP files (read_ssp, write_ssp);
the project's FMUs (build_controller, build_plant) and their standard closed loop. The names are imported on
first use, so `python -m cosim.cli` installs its signal handlers before numpy and fmpy load.

The package is in layers, each importing only those below it: api, cli, checks, experiments, sweep, analysis, fmus,
formats, master, platform, errors (README, "Architecture")."""
from __future__ import annotations

from cosim.platform.lazy_exports import lazy_exports

_EXPORTS = {"PartialResultError": "master.execution", "SimulationConfig": "master.execution",
            "simulate": "api", "plot_result": "api", "ConfigurationError": "errors", "SimulationError": "errors",
            "Component": "master.system", "Connection": "master.system", "System": "master.system",
            **{name: "master.signals" for name in ("Chirp", "Constant", "Ramp", "Sine", "Step", "Table")},
            "read_ssp": "formats.ssp", "write_ssp": "formats.ssp", "read_system_file": "formats.system_file",
            "build_controller": "fmus.build", "build_signal_source": "fmus.build", "build_plant": "fmus.plant_build",
            "standard_closed_loop": "fmus.standard_loop"}

__version__ = "0.1.0"
__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
