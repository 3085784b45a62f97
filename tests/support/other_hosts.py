"""The same systems in two independent co-simulation masters, read through their APIs (not their CSV writers):
ecos (ecospy) and OSP libcosim (libcosimpy). Variables are named 'component.variable'."""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile

import numpy as np


def ecos_run(variable: str, steps: int, h: float, ssp=None, fmus: dict | None = None, connections=(),
             values: dict | None = None) -> np.ndarray:
    """`variable` after initialization and after each of `steps` steps of h [s] in ecos, from an SSP archive
    (its parameter set initialValues) or built from fmus {name: Fmu}, connections [(source, target)] and values
    {name: {var: value}}."""
    with _private_temporary_folder():
        return _ecos_run(variable, steps, h, ssp, fmus, connections, values)


@contextlib.contextmanager
def _private_temporary_folder():
    """TMPDIR pointed at a new folder while ecos runs, removed after: ecos unpacks every SSP into an ecos_ssp_*
    folder of the system's temporary folder and leaves it there (hundreds per suite run)."""
    folder, before = tempfile.mkdtemp(prefix="ecos-run."), os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = folder
    try:
        yield folder
    finally:
        if before is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = before
        shutil.rmtree(folder, ignore_errors=True)


def _ecos_run(variable, steps, h, ssp, fmus, connections, values) -> np.ndarray:
    from ecospy import EcosSimulation, EcosSimulationStructure

    structure = None
    if ssp is not None:
        sim, parameter_set = EcosSimulation(ssp_path=str(ssp), step_size=h), "initialValues"
    else:
        structure = EcosSimulationStructure()
        for name, fmu in fmus.items():
            structure.add_model(name, str(fmu.path))
        for source, target in connections:
            structure.make_real_connection(source.replace(".", "::"), target.replace(".", "::"))
        structure.add_parameter_set("values", {f"{name}::{k}": v for name, vs in (values or {}).items()
                                               for k, v in vs.items()})
        sim, parameter_set = EcosSimulation(structure=structure, step_size=h), "values"
    identifier = variable.replace(".", "::")
    try:
        assert sim.init(parameter_set=parameter_set) is not False
        trajectory = [sim.get_real(identifier)]
        for _ in range(steps):
            sim.step(1)
            trajectory.append(sim.get_real(identifier))
        sim.terminate()
    finally:
        sim.free()
        if structure is not None:
            structure.free()
    return np.array(trajectory)


def libcosim_run(variable: str, steps: int, h: float, fmus: dict, connections=(),
                 values: dict | None = None) -> np.ndarray:
    """`variable` after each of `steps` steps in libcosim, which initializes on its first step (so the record
    starts at t = h); ints in `values` are set as Integers."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(round(h * 1e9))
    index = {name: execution.add_local_slave(CosimLocalSlave(str(fmu.path), name)) for name, fmu in fmus.items()}
    for source, target in connections:
        (sc, sv), (tc, tv) = source.split("."), target.split(".")
        execution.connect_real_variables(index[sc], fmus[sc].vr[sv], index[tc], fmus[tc].vr[tv])
    for name, vs in (values or {}).items():
        for k, v in vs.items():
            setter = execution.integer_initial_value if isinstance(v, int) else execution.real_initial_value
            setter(index[name], fmus[name].vr[k], v)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    component, name = variable.split(".")
    trajectory = []
    for _ in range(steps):
        execution.step(1)
        trajectory.append(observer.last_real_values(index[component], [fmus[component].vr[name]])[0])
    return np.array(trajectory)
