"""PHDController.fmu refuses bad parameters and inputs the FMI way: non-OK status, a message naming the variable,
its value and the allowed range, a host that survives, an instance that can still be freed, new instances that run. The native twin refuses a tunable parameter made bad during the run too (the tests of the
C twins' other refusals: test_native_twins_refuse_like_python.py).
"""
import math

import pytest

from tests.support.fmi_host import FMICallException, refused_at_initialization

ERROR, FATAL, DISCARD = 3, 4, 2
REFUSED_DURING_RUN = {"python": FATAL, "native": ERROR}  # pythonfmu cannot return fmi2Error
BAD = [
    ("k", -1.0, {}, "k = -1.0 is negative; it must be >= 0"),
    ("beta", 1.0, {}, "beta = 1.0 is outside the allowed range 0 <= beta < 1"),
    ("beta", -0.2, {}, "beta = -0.2 is outside the allowed range 0 <= beta < 1"),
    ("delta", -0.1, {}, "delta = -0.1 is negative; it must be >= 0"),
    ("delta", 0.0, {"law": 1}, "delta = 0.0 is not allowed with law = 1"),
    ("nu", -0.5, {}, "nu = -0.5 is negative; it must be >= 0"),
    ("b", -3.0, {"law": 2}, "b = -3.0 is negative; it must be >= 0"),
    ("wc", -120.0, {}, "wc = -120.0 is negative; it must be >= 0"),
    ("tau_max", -1.0, {}, "tau_max = -1.0 is negative; it must be >= 0"),
    ("law", 4, {}, "law = 4 is not allowed; it must be 1 (PHD), 2 (PD) or 3 (hysteretic)"),
    ("law", 0, {}, "law = 0 is not allowed"),
    ("k", math.nan, {}, "k = nan is not finite"),
    ("mgl_ff", math.inf, {}, "mgl_ff = inf is not finite"),
    ("beta", -math.inf, {}, "beta = -inf is not finite"),
]


def ok_run(controller_fmu):
    """A fresh instance initializes and steps normally."""
    c = controller_fmu.instance("fresh")
    try:
        c.initialize(q_des=1.0)
        c.step(0.0, 1e-3)
        return c.get("tau")
    finally:
        c.free()


@pytest.mark.parametrize("name,value,others,message", BAD)
def test_bad_parameter_is_refused_at_initialization(controller_fmu, name, value, others, message):
    status, log = refused_at_initialization(controller_fmu, {**others, name: value})
    assert status == FATAL and message in log, log
    assert ok_run(controller_fmu) == pytest.approx(52.79)


@pytest.mark.parametrize("twin", ["python", "native"])
def test_tunable_parameter_made_bad_during_the_run_is_refused_at_the_next_step(twin_fmus, twin):
    controller_fmu = twin_fmus[0]
    c = controller_fmu.instance("tuned")
    c.initialize(q_des=1.0)
    c.step(0.0, 1e-3)
    c.set(beta=1.5)
    with pytest.raises(FMICallException) as caught:
        c.step(1e-3, 1e-3)
    assert caught.value.status == REFUSED_DURING_RUN[twin]
    assert "beta = 1.5 is outside the allowed range 0 <= beta < 1" in c.texts()
    if twin == "native":  # fmi2Error, not fmi2Fatal: the host may fix it and go on
        assert "tuned: parameter beta = 1.5 is outside the allowed range 0 <= beta < 1" in c.texts()
        c.set(beta=0.5)
        c.step(1e-3, 1e-3)
        assert c.get("tau") == pytest.approx(52.79)
    c.free()
    assert ok_run(controller_fmu) == pytest.approx(52.79)


@pytest.mark.parametrize("name", ["q_des", "qd_des", "q", "qd"])
def test_non_finite_input_is_refused_at_that_step(controller_fmu, name):
    c = controller_fmu.instance("nan_input")
    c.initialize(q_des=1.0)
    c.step(0.0, 1e-3)
    tau_before = c.get("tau")
    c.set(**{name: math.nan})
    with pytest.raises(FMICallException) as caught:
        c.step(1e-3, 1e-3)
    assert caught.value.status == DISCARD
    assert f"input {name} = nan is not finite" in c.texts() and "t = 0.001 s" in c.texts(), c.texts()
    assert c.get("tau") == tau_before  # the last valid torque is held
    c.free()


def test_non_finite_input_at_initialization_is_refused(controller_fmu):
    status, log = refused_at_initialization(controller_fmu, {"q": math.inf})
    assert status == FATAL and "input q = inf is not finite" in log, log
    assert ok_run(controller_fmu) == pytest.approx(52.79)
