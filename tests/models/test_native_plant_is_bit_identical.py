"""The C twin of ArmPlant gives the pythonfmu FMU's outputs bit for bit: steps, chirps, delays on and off the
step grid, the actuator loop on and off, disturbances, encoder quantization and seeded Gaussian noise (the C
reproduces Python's Mersenne Twister and random.gauss), and FMU states saved and restored mid-run."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.support.plant_runs import OUTPUTS, run_plant

H = 1e-3
CASES = {
    "step_default_actuator": ({}, lambda n: 1.0, lambda n: 0.0),
    "chirp_gravity_friction": ({"mgl": 2.0, "b_visc": 0.05, "q0": 0.3, "qd0": -0.4},
                               lambda n: 2.0 * math.sin(2 * math.pi * (0.5 + 5.0 * n * H) * n * H),
                               lambda n: 0.0),
    "delay_off_grid": ({"sea_delay": 0.0025, "mgl": 1.0}, lambda n: float(n % 400 < 200),
                       lambda n: 0.1 * math.cos(n * H)),
    "no_delay": ({"sea_delay": 0.0, "sea_zeta": 1.3}, lambda n: math.sin(20 * n * H), lambda n: 0.0),
    "ideal_actuator_delayed": ({"sea_wn": 0.0, "sea_delay": 0.0017, "mgl": 3.0},
                               lambda n: math.sin(3 * n * H), lambda n: -0.2),
    "ideal_actuator_no_delay": ({"sea_wn": 0.0, "sea_delay": 0.0, "J": 0.05, "b_visc": 0.3},
                                lambda n: 1.0 - 2.0 * (n > 700), lambda n: 0.0),
    "encoder_quantized": ({"enc_res": 2 * math.pi / 4096}, lambda n: 0.5, lambda n: 0.0),
    "encoder_noise_seeded": ({"enc_res": 1e-3, "noise_std": 2e-4, "seed": 42, "mgl": 1.5},
                             lambda n: math.sin(7 * n * H), lambda n: 0.0),
    "encoder_noise_negative_seed": ({"noise_std": 1e-3, "seed": -2_147_483_648}, lambda n: 0.2, lambda n: 0.0),
}


def assert_bits_equal(native: dict, python: dict, what: str) -> None:
    for name in OUTPUTS:
        a, b = native[name], python[name]
        differ = np.flatnonzero(a.view(np.int64) != b.view(np.int64))
        assert differ.size == 0, (f"{what}.{name}: {differ.size} of {a.size} differ, first at step {differ[0]}: "
                                  f"native {a[differ[0]]!r} python {b[differ[0]]!r}")


@pytest.mark.parametrize("case", CASES)
def test_native_plant_outputs_equal_python_bit_for_bit(plant_fmu, plant_native_fmu, case):
    params, tau_cmd, tau_dist = CASES[case]
    python = run_plant(plant_fmu, params, 1500, H, tau_cmd, tau_dist)
    native = run_plant(plant_native_fmu, params, 1500, H, tau_cmd, tau_dist)
    assert np.ptp(python["q"]) > 1e-3, "the arm moved"
    assert_bits_equal(native, python, case)


def test_noise_is_exercised_and_seeds_differ(plant_native_fmu):
    """Guards against a vacuous noise check: the noise is there, and another seed gives other readings."""
    params, tau_cmd, tau_dist = CASES["encoder_noise_seeded"]
    a = run_plant(plant_native_fmu, params, 200, H, tau_cmd, tau_dist)
    b = run_plant(plant_native_fmu, {**params, "seed": 43}, 200, H, tau_cmd, tau_dist)
    assert np.std(a["q_meas"] - a["q"]) == pytest.approx(2e-4 * math.sqrt(1 + 1e-6 / 12 / 4e-8), rel=0.3)
    assert not np.array_equal(a["q_meas"], b["q_meas"])


def replayed(fmu, serialize: bool) -> tuple[np.ndarray, np.ndarray]:
    """q_meas of steps 300..599 run twice: straight on, and again after restoring the state saved at step 300."""
    p = fmu.instance("replay")
    slave = p.slave
    try:
        p.initialize(sea_delay=0.0023, noise_std=1e-3, seed=5, mgl=1.0)
        for n in range(300):
            p.set(tau_cmd=math.sin(0.01 * n))
            p.step(n * H, H)
        state = slave.getFMUstate()
        if serialize:
            state = slave.deSerializeFMUstate(slave.serializeFMUstate(state))
        runs = []
        for _ in range(2):
            slave.setFMUstate(state)
            values = []
            for n in range(300, 600):
                p.set(tau_cmd=math.sin(0.01 * n))
                p.step(n * H, H)
                values.append(p.get("q_meas"))
            runs.append(np.array(values))
        slave.freeFMUstate(state)
    finally:
        p.free()
    return runs[0], runs[1]


@pytest.mark.parametrize("serialize", [False, True], ids=["state", "serialized_state"])
def test_native_state_replays_like_python(plant_fmu, plant_native_fmu, serialize):
    native_first, native_again = replayed(plant_native_fmu, serialize)
    python_first, _ = replayed(plant_fmu, False)
    assert np.array_equal(native_first.view(np.int64), native_again.view(np.int64))
    assert np.array_equal(native_first.view(np.int64), python_first.view(np.int64))
