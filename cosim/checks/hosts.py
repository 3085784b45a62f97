"""One System run in one co-simulation host: this project's master, or the System exported as SSP 1.0 and read by
ecos (PyPI `ecospy`) or OSP libcosim (PyPI `libcosimpy`). Values are read through the hosts' APIs after every step,
not through their CSV writers (ecos's keeps 6 decimals). ecos and libcosim feed the FMUs as the master's
`jacobi-exchange-after-step` does (README, "The co-simulation master"): all step, then every output is read before
any input is set; ecos's values are read after that exchange, libcosim's before it (an output with direct
feedthrough shows one row later there). libcosim initializes on its first step, so its record starts at t = step.
Signals cannot be expressed in SSP: for ecos and libcosim each one becomes a SignalSource.fmu instance
(cosim.fmus.signal_sources). Before a host loads anything, cosim.checks.host_support decides whether it can run every
FMU of the system (HostCannotRun: libcosim and FMI 3.0, ecos and clocked FMI 3.0 FMUs).
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

HOSTS = ("master", "ecos", "libcosim")


class HostError(RuntimeError):
    """A host could not run the system (not installed, refused it, or failed)."""


def run_in_host(host: str, system, stop_time: float, step: float, variables, algorithm: str = "gauss-seidel",
                signal_source=None):
    """(time [s], {variable: values}) of `variables` ('component.variable') on the grid n*step; signal_source:
    SignalSource.fmu, which carries the system's signals into ecos and libcosim. HostCannotRun (one line naming the
    host, the FMU and why) before anything is loaded when the host cannot run one of the system's FMUs."""
    from cosim.checks.host_support import check_host_can_run

    check_host_can_run(host, system)
    n_steps = round(stop_time / step)
    if host == "master":
        from cosim.master.execution import SimulationConfig, simulate

        r = simulate(system, SimulationConfig(stop_time=stop_time, step=step, algorithm=algorithm, progress=False))
        # as numbers, as the other hosts give them (an Integer or Boolean column too)
        return np.asarray(r["time"]), {v: np.asarray(r[v], dtype=np.float64) for v in variables}
    if system.signals:
        if signal_source is None:
            raise HostError(f"host {host}: the signals on {sorted(system.signals)} need SignalSource.fmu")
        from cosim.fmus.signal_sources import with_signal_sources

        try:
            system = with_signal_sources(system, signal_source)
        except ValueError as error:  # a signal SignalSource.fmu cannot carry (on an Integer/Boolean input)
            raise HostError(f"host {host}: {error}") from None
    if host == "ecos":
        return _ecos(system, stop_time, step, n_steps, variables)
    if host == "libcosim":
        return _libcosim(system, stop_time, step, n_steps, variables)
    raise HostError(f"host {host!r} is not known; choose one of {list(HOSTS)}")


def _ecos(system, stop_time: float, step: float, n_steps: int, variables):
    try:
        from ecospy import EcosSimulation
    except ImportError as error:
        raise HostError(f"host ecos needs the package ecospy (pip install ecospy): {error}") from None
    from cosim.formats.ssp import write_ssp

    with tempfile.TemporaryDirectory(prefix="phd_cosim_ecos_") as folder:
        ssp = write_ssp(system, Path(folder) / "system.ssp", name="check", stop_time=stop_time)
        sim = EcosSimulation(ssp_path=str(ssp), step_size=step)
        names = [v.replace(".", "::") for v in variables]
        try:
            if sim.init(parameter_set="initialValues") is False:
                raise HostError("host ecos: initialization failed")
            rows = [[sim.get_real(n) for n in names]]
            for _ in range(n_steps):  # one step at a time: step_until can stop one step short
                sim.step(1)
                rows.append([sim.get_real(n) for n in names])
            sim.terminate()
        finally:
            sim.free()
    values = np.array(rows)
    return np.arange(n_steps + 1) * step, {v: values[:, i] for i, v in enumerate(variables)}


def _libcosim(system, stop_time: float, step: float, n_steps: int, variables):
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except ImportError as error:
        raise HostError(f"host libcosim needs the package libcosimpy (pip install libcosimpy): {error}") from None
    from cosim.formats.ssp import write_ssp

    log_output_level(CosimLogLevel.WARNING)
    with tempfile.TemporaryDirectory(prefix="phd_cosim_libcosim_") as folder:
        ssp = write_ssp(system, Path(folder) / "system.ssp", name="check", stop_time=stop_time)
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(step * 1e9))  # time in ns
        observer = CosimObserver.create_last_value()
        execution.add_observer(observer)
        wanted = []
        for name in variables:
            component, variable = name.split(".", 1)
            index = execution.slave_index_from_instance_name(component)
            refs = {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference
                    for v in execution.slave_variables(index)}
            wanted.append((index, refs[variable]))
        rows = []
        for _ in range(n_steps):
            if not execution.step(1):
                raise HostError(f"host libcosim: step {len(rows) + 1} failed")
            rows.append([observer.last_real_values(index, [ref])[0] for index, ref in wanted])
    values = np.array(rows)
    return np.arange(1, n_steps + 1) * step, {v: values[:, i] for i, v in enumerate(variables)}
