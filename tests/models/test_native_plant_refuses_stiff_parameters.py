"""The C plant refuses a step that needs more than MAX_SUBSTEPS RK4 substeps per integrated piece, as the Python
plant does (PlantParameterError, which pythonfmu turns into fmi2Fatal; the C twin returns fmi2Error), with the
same sentence; a step just within the bound is taken by both, with the same outputs."""
from __future__ import annotations

import re

import numpy as np
import pytest

from plants.ArmPlant.arm_dynamics import MAX_SUBSTEPS, PlantParams
from tests.support.fmi_host import FMICallException

pytestmark = pytest.mark.gcc
ERROR, FATAL = 3, 4
H = 1e-3

STIFF = {  # the parameter(s) that make the fastest mode, named in the sentence
    "friction": {"J": 1e-6, "b_visc": 100.0},
    "gravity": {"J": 1e-7, "mgl": 5e4},
    "actuator": {"sea_wn": 1e6, "sea_zeta": 0.7},
    "overdamped_actuator_delayed": {"sea_wn": 2e5, "sea_zeta": 3.0, "sea_delay": 0.0013},
}


def refused_step(fmu, params: dict) -> tuple[int, str]:
    inst = fmu.instance("stiff")
    try:
        inst.initialize(**params)
        try:
            for n in range(3):
                inst.set(tau_cmd=float(n + 1))
                inst.step(n * H, H)
        except FMICallException as error:
            return error.status, inst.texts()
        raise AssertionError(f"{fmu.path.name} took 3 steps with {params}")
    finally:
        inst.free()


def sentence(log: str) -> str:
    found = re.search(r"((?:mgl|b_visc|sea_wn) = .* makes the plant's fastest mode .* or the communication step)", log)
    assert found, log
    return found.group(1)


@pytest.mark.parametrize("case", STIFF)
def test_a_step_needing_too_many_substeps_is_refused_with_the_python_sentence(plant_fmu, plant_native_fmu, case):
    params = STIFF[case]
    assert H / PlantParams(**params).max_substep > MAX_SUBSTEPS, "the case is stiff enough"
    python_status, python_log = refused_step(plant_fmu, params)
    native_status, native_log = refused_step(plant_native_fmu, params)
    assert python_status == FATAL and native_status == ERROR
    assert sentence(native_log) == sentence(python_log), (native_log, python_log)


def test_a_step_within_the_bound_is_taken_by_both_with_the_same_outputs(plant_fmu, plant_native_fmu):
    params = {"sea_wn": 4.9e5, "sea_zeta": 0.7}  # 9800 substeps per 1 ms step
    assert 9000 < H / PlantParams(**params).max_substep <= MAX_SUBSTEPS
    outputs = []
    for fmu in (plant_fmu, plant_native_fmu):
        inst = fmu.instance("within")
        try:
            inst.initialize(**params)
            inst.set(tau_cmd=1.0)
            inst.step(0.0, H)
            outputs.append(np.array([inst.get(name) for name in ("q", "qd", "tau_act")]))
        finally:
            inst.free()
    assert outputs[0].view(np.int64).tolist() == outputs[1].view(np.int64).tolist()
