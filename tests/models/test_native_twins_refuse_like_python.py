"""The C twins refuse what the Python FMUs refuse, with the same sentence: bad parameters at
exitInitializationMode (as fmi2Error, which pythonfmu cannot return: it gives fmi2Fatal), and non-finite inputs
with fmi2Discard plus a request to terminate. Bad parameters tuned during the run are refused at the next doStep by
both twins: test_controller_rejects_bad_input.py."""
from __future__ import annotations

import math

import pytest

from tests.support.fmi_host import FMICallException, refused_at_initialization
from tests.models.test_controller_rejects_bad_input import BAD as CONTROLLER_BAD
from tests.models.test_plant_rejects_bad_input import BAD as PLANT_BAD

pytestmark = pytest.mark.gcc
ERROR, FATAL, DISCARD = 3, 4, 2
CASES = [("controller", *row) for row in CONTROLLER_BAD] + [("plant", *row) for row in PLANT_BAD]
TWINS = {"controller": ("controller_fmu", "controller_native_fmu"), "plant": ("plant_fmu", "plant_native_fmu")}


def error_lines(log: str) -> list[str]:
    return [line for line in log.splitlines() if " is " in line and "Traceback" not in line]


@pytest.mark.parametrize("model,name,value,others,message", CASES,
                         ids=[f"{c[0]}-{c[1]}={c[2]}" for c in CASES])
def test_bad_parameter_gives_error_with_the_python_sentence(request, model, name, value, others, message):
    python, native = (request.getfixturevalue(f) for f in TWINS[model])
    python_status, python_log = refused_at_initialization(python, {**others, name: value})
    native_status, native_log = refused_at_initialization(native, {**others, name: value})
    assert python_status == FATAL and native_status == ERROR
    assert message in native_log, native_log
    assert error_lines(native_log) == error_lines(python_log)[:1], (native_log, python_log)


def test_every_problem_is_named_at_once(controller_native_fmu):
    status, log = refused_at_initialization(controller_native_fmu, {"k": -1.0, "beta": 2.0, "law": 9})
    assert status == ERROR
    assert ("refused: parameter law = 9 is not allowed; it must be 1 (PHD), 2 (PD) or 3 (hysteretic); parameter"
            " k = -1.0 is negative; it must be >= 0; parameter beta = 2.0 is outside the allowed range 0 <= beta"
            " < 1") in log, log


@pytest.mark.parametrize("model,name", [("controller", "qd"), ("plant", "tau_dist")])
def test_non_finite_input_is_discarded_and_asks_to_terminate(request, model, name):
    python, native = (request.getfixturevalue(f) for f in TWINS[model])
    texts = []
    for fmu in (python, native):
        instance = fmu.instance("nan_input")
        instance.initialize()
        instance.step(0.0, 1e-3)
        instance.set(**{name: math.nan})
        with pytest.raises(FMICallException) as caught:
            instance.step(1e-3, 1e-3)
        assert caught.value.status == DISCARD
        assert instance.slave.getBooleanStatus(3)  # fmi2Terminated: the FMU asks to end the run
        texts.append(instance.texts())
        instance.free()
    assert f"input {name} = nan is not finite" in texts[1] and texts[1] == texts[0], texts


def test_unknown_value_reference_and_wrong_guid_are_refused(controller_native_fmu):
    from fmpy.fmi2 import FMU2Slave

    c = controller_native_fmu.instance("vr")
    with pytest.raises(FMICallException):
        c.slave.getReal([99])
    with pytest.raises(FMICallException):
        c.slave.setReal([controller_native_fmu.vr["tau"]], [1.0])  # an output
    assert "valueReference 99 is not a Real variable" in c.texts()
    c.free()
    md = controller_native_fmu.md
    slave = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=controller_native_fmu.unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="wrong_guid")
    with pytest.raises(Exception, match="nstantiat"):
        slave.instantiate()
