"""A design map instantiates its two FMUs hundreds of times in one process: the FMU file is checked and its
description parsed once while the file is unchanged (a rewritten file is opened afresh), fmpy's function table is
derived once per class, and a sweep's FMU file that is gone is not served from an earlier sweep's table."""
from __future__ import annotations

import inspect
import shutil

import pytest
from fmpy.fmi2 import FMU2Slave

from cosim.platform.fmpy_fast_load import FMU2SlaveFastLoad
from cosim.errors import ConfigurationError
from cosim.master.fmi.fmi2_cs import FmuSlave
from cosim.master.fmi.files import open_fmu
from cosim.sweep import runner


def function_table(fmu) -> dict:
    return {name: (f.argnames, list(f.argtypes), f.restype) for name, f in fmu._functions.items()}


@pytest.mark.parametrize("fixture", ["controller_native_fmu", "plant_fmu"])
def test_the_fast_loader_sets_fmpys_function_table(request, fixture):
    fmu = request.getfixturevalue(fixture)
    md, folder = open_fmu("x", fmu.path)
    kwargs = dict(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="x")
    reference = function_table(FMU2Slave(**kwargs))
    first, second = FMU2SlaveFastLoad(**kwargs), FMU2SlaveFastLoad(**kwargs)
    assert function_table(first) == reference == function_table(second)
    assert len(reference) >= 30 and all(f"fmi2{n}" in reference for n in ("DoStep", "GetReal", "Instantiate"))


def test_later_instances_do_not_inspect_signatures_and_still_run(controller_native_fmu, monkeypatch):
    FmuSlave("warm", controller_native_fmu.path).fmu.freeInstance()

    def refuse(*args, **kwargs):
        raise AssertionError("inspect.signature called again")

    monkeypatch.setattr(inspect, "signature", refuse)
    slave = FmuSlave("again", controller_native_fmu.path)
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    slave.fmu.exitInitializationMode()
    tau = slave.reals_out(["tau"])
    slave.fmu.doStep(0.0, 1e-3)
    assert len(tau.get()) == 1
    slave.fmu.terminate()
    slave.fmu.freeInstance()


def test_a_rewritten_file_is_opened_afresh(controller_native_fmu, plant_native_fmu, tmp_path):
    path = tmp_path / "model.fmu"
    shutil.copy(controller_native_fmu.path, path)
    md, _ = open_fmu("c", path)
    assert open_fmu("c", path)[0] is md  # unchanged: parsed once
    shutil.copy(plant_native_fmu.path, path)
    assert open_fmu("c", path)[0].coSimulation.modelIdentifier == "ArmPlant_native"
    path.write_bytes(b"not a zip any more")
    with pytest.raises(ConfigurationError, match="not an FMU"):
        open_fmu("c", path)
    path.unlink()
    with pytest.raises(ConfigurationError, match="does not exist"):
        open_fmu("c", path)


def test_a_sweep_fmu_that_is_gone_is_not_served_from_an_earlier_sweep(controller_native_fmu, tmp_path):
    """Two sweeps in one worker (paper runs both design maps so) build the same twin into two temporary folders:
    equal bytes, so one key; the first folder is removed before the second sweep runs."""
    first, second = tmp_path / "a.fmu", tmp_path / "b.fmu"
    shutil.copy(controller_native_fmu.path, first)
    shutil.copy(controller_native_fmu.path, second)
    key = "same-content-key"
    runner._FILES.pop(key, None)
    try:
        assert runner.local_fmu(key, str(first)) == str(first)
        first.unlink()
        assert runner.local_fmu(key, str(second)) == str(second)
        assert runner.local_fmu(key, str(first)) == str(second)  # still there: kept
    finally:
        runner._FILES.pop(key, None)
