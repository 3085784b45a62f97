"""ArmPlant.fmu refuses bad parameters and inputs as the controller does: non-OK status, a message naming variable,
value and allowed range, the host survives, the instance is freed, new instances run."""
import math

import pytest

from tests.support.fmi_host import FMICallException, refused_at_initialization

FATAL, DISCARD = 4, 2
BAD = [
    ("J", 0.0, {}, "J = 0.0 is not allowed; the inertia must be > 0"),
    ("J", -0.187, {}, "J = -0.187 is not allowed; the inertia must be > 0"),
    ("sea_wn", -1.0, {}, "sea_wn = -1.0 is negative; it must be >= 0"),
    ("sea_zeta", 0.0, {}, "sea_zeta = 0.0 is not allowed with sea_wn > 0; it must be > 0"),
    ("sea_zeta", -0.7, {}, "sea_zeta = -0.7 is not allowed with sea_wn > 0; it must be > 0"),
    ("sea_delay", -1e-3, {}, "sea_delay = -0.001 is negative; it must be >= 0"),
    ("enc_res", -1e-4, {}, "enc_res = -0.0001 is negative; it must be >= 0"),
    ("noise_std", -1e-3, {}, "noise_std = -0.001 is negative; it must be >= 0"),
    ("b_visc", -0.5, {}, "b_visc = -0.5 is negative; it must be >= 0"),
    ("J", math.nan, {}, "J = nan is not finite"),
    ("mgl", math.inf, {}, "mgl = inf is not finite"),
    ("q0", -math.inf, {}, "q0 = -inf is not finite"),
]


def fresh_run_works(plant_fmu):
    p = plant_fmu.instance("fresh")
    try:
        p.initialize()
        for n in range(3):
            p.set(tau_cmd=1.0)
            p.step(n * 1e-3, 1e-3)
        return p.get("tau_act") > 0.0 and p.get("q") > 0.0
    finally:
        p.free()


@pytest.mark.parametrize("name,value,others,message", BAD)
def test_bad_parameter_is_refused_at_initialization(plant_fmu, name, value, others, message):
    status, log = refused_at_initialization(plant_fmu, {**others, name: value})
    assert status == FATAL and message in log, log
    assert fresh_run_works(plant_fmu)


def test_zero_zeta_is_fine_for_the_ideal_actuator(plant_fmu):
    p = plant_fmu.instance("ideal")
    p.initialize(sea_wn=0.0, sea_zeta=0.0)
    p.step(0.0, 1e-3)
    p.free()


def test_inertia_made_bad_during_the_run_is_refused_at_the_next_step(plant_fmu):
    p = plant_fmu.instance("tuned")
    p.initialize()
    p.step(0.0, 1e-3)
    p.set(J=-1.0)
    with pytest.raises(FMICallException) as caught:
        p.step(1e-3, 1e-3)
    assert caught.value.status == FATAL and "J = -1.0 is not allowed" in p.texts()
    p.free()
    assert fresh_run_works(plant_fmu)


@pytest.mark.parametrize("name", ["tau_cmd", "tau_dist"])
def test_non_finite_input_is_refused_at_that_step(plant_fmu, name):
    p = plant_fmu.instance("nan_input")
    p.initialize()
    p.step(0.0, 1e-3)
    p.set(**{name: math.nan})
    with pytest.raises(FMICallException) as caught:
        p.step(1e-3, 1e-3)
    assert caught.value.status == DISCARD
    assert f"input {name} = nan is not finite" in p.texts() and "t = 0.001 s" in p.texts(), p.texts()
    p.free()
