"""The adapters from FMI to the master's component interface (cosim.master.fmu_interface): FMU files opened and
checked once (files), FMI 2.0 co-simulation (fmi2_cs), FMI 2.0 and 3.0 model exchange integrated by the master
(fmi2_me, fmi3_me: what they share is me_integration, with a solver of cosim.master.integrators), FMI 3.0
co-simulation (fmi3_cs; with periodic input clocks fmi3_clocks; variable_types says how the loops see its types),
and `instantiate`, which picks the adapter from the model description
and the component's `interface`. These are the only modules of the master that name an FMI function or import
fmpy's fmi2 or fmi3 module."""
from __future__ import annotations

from pathlib import Path

from cosim.errors import ConfigurationError
# importing open_fmu registers the exit hooks (extracted files, pooled instances)
from cosim.master.fmi.files import SUPPORTED, model_exchange_problem, open_fmu, unsupported_kind

INTERFACES = ("co-simulation", "model-exchange")  # what a component may ask for (Component.interface)


def instantiate(name: str, fmu_path, reuse: bool = True, interface: str | None = None, solver=None,
                event_mode: bool = False, early_return: bool = False):
    """An FmuInstance of the FMU file `fmu_path` named `name`, through the adapter for its FMI version and
    interface; ConfigurationError names the component when no adapter fits. reuse: see FmuSlave.

    interface: 'co-simulation' (the FMU's co-simulation interface), 'model-exchange' (its model-exchange one, the
    master integrating its states with `solver`, a cosim.master.integrators.SolverOptions; None: CVode as fmpy)
    or None: co-simulation when the FMU has it, else model exchange. event_mode: an FMI 3.0 co-simulation FMU runs
    with Event Mode though it has no clocks (fmi3_clocks; one with clocks always does). early_return: an FMI 3.0 FMU
    with output clocks that declares mightReturnEarlyFromDoStep may return early (the run can split its steps)."""
    if interface not in (None, *INTERFACES):
        raise ConfigurationError(f"component {name!r}: interface = {interface!r} is not known; choose one of "
                                 f"{', '.join(INTERFACES)}")
    md, _ = open_fmu(name, fmu_path)  # checked and parsed once per file (the adapter opens it again for free)
    version = str(md.fmiVersion)
    if event_mode and (version != "3.0" or interface == "model-exchange"):
        raise ConfigurationError(f"component {name!r}: event_mode is true but {Path(fmu_path).name} is an FMI "
                                 f"{version} FMU run as {interface or 'co-simulation'}; Event Mode is FMI 3.0 "
                                 "co-simulation's")
    if version in ("2.0", "3.0") and interface == "model-exchange" and md.modelExchange is None:
        raise ConfigurationError(f"component {name!r}: interface = 'model-exchange' but {Path(fmu_path).name} has "
                                 "no model-exchange interface (it is co-simulation only)")
    if version in ("2.0", "3.0") and interface == "co-simulation" and md.coSimulation is None:
        raise ConfigurationError(f"component {name!r}: interface = 'co-simulation' but {Path(fmu_path).name} has "
                                 "no co-simulation interface (it is model-exchange only: use interface "
                                 "model-exchange)")
    if version == "2.0" and md.coSimulation is not None and interface != "model-exchange":
        from cosim.master.fmi.fmi2_cs import FmuSlave

        return FmuSlave(name, fmu_path, reuse)
    if version == "2.0" and md.modelExchange is not None:
        from cosim.master.fmi.fmi2_me import FmuModel

        return FmuModel(name, fmu_path, solver)
    if version == "3.0" and md.modelExchange is not None and (interface == "model-exchange" or md.coSimulation is None):
        problem = model_exchange_problem(md)
        if problem:
            raise ConfigurationError(f"component {name!r}: {Path(fmu_path).name} is {problem}; {SUPPORTED}")
        from cosim.master.fmi.fmi3_me import FmuModel3

        return FmuModel3(name, fmu_path, solver)
    if version == "3.0" and md.coSimulation is not None and unsupported_kind(md) is None:
        if event_mode or any(v.type == "Clock" for v in md.modelVariables):
            from cosim.master.fmi.fmi3_clocks import ClockedSlave3

            return ClockedSlave3(name, fmu_path, reuse, early_return)
        from cosim.master.fmi.fmi3_cs import FmuSlave3

        return FmuSlave3(name, fmu_path, reuse)
    raise ConfigurationError(f"component {name!r}: {Path(fmu_path).name} is {unsupported_kind(md)}; {SUPPORTED}")


def declared_clock_periods(name: str, fmu_path) -> list:
    """The periodic input clocks whose interval an FMI 3.0 co-simulation FMU's model description declares (constant
    ones), as fmi3_clocks.PeriodicClock (name, interval, shift [s], exact_interval, exact_shift), before any
    instance exists; [] for other FMUs."""
    md, _ = open_fmu(name, fmu_path)
    if str(md.fmiVersion) != "3.0" or md.coSimulation is None:
        return []
    from cosim.master.fmi.fmi3_clocks import PERIODIC, declared_clocks

    return [c for c in declared_clocks(md, fmu_path) if c.variability in PERIODIC and c.interval is not None]


__all__ = ["INTERFACES", "declared_clock_periods", "instantiate"]
