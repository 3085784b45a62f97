"""The native twins' shortcuts change no bit (fmu_src/native/common/exact_shortcuts.h and the caches of the C
models): a zero coefficient skips sin only where the skipped term cannot change the result (the signed-zero cases
are computed in full), derived values (max_substep, the substep count) follow tunable parameters changed mid-run,
and the parameter check that runs only after a change still refuses a bad value set mid-run."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tests.models.model_exchange_host import MeInstance
from tests.models.test_native_law_is_bit_identical import STEPPED, random_rows, taus

H = 1e-3
OUTPUTS = ("q", "qd", "q_meas", "qd_meas", "tau_act")


def bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", x))[0]


# (q, qd, tau_dist, mgl, b_visc): x = (q, qd, -0.0, 0.0), so the torque sum tau_act + tau_dist is -0.0 when
# tau_dist = -0.0: the cases where the skipped zero terms decide the sign of der(qd)
SIGNED_ZERO_CASES = [
    (-0.5, 1.0, -0.0, 0.0, 0.0),   # -0 - 0*sin(-0.5) = -0 - -0 = +0: skipping the sin term would give -0
    (0.5, 1.0, -0.0, 0.0, 0.0),    # -0 - +0 = -0, then -0 - 0*1 = -0
    (0.5, -1.0, -0.0, 0.0, 0.0),   # -0 - +0 = -0, then -0 - 0*(-1) = +0: skipping the friction term would give -0
    (-0.5, 1.0, -0.0, -0.0, 0.0),  # mgl = -0.0
    (-0.5, 1.0, 0.0, 0.0, 0.0),    # torque sum +0
    (1e300, -2.0, 3.0, 0.0, 0.0),  # finite nonzero sum: the skipped terms are exact
]


def equation_der_qd(q, qd, tau_act, tau_dist, mgl, b_visc, J):
    """J*qdd = tau_act + tau_dist - mgl*sin(q) - b_visc*qd, evaluated left to right in IEEE doubles (Python)."""
    return (tau_act + tau_dist - mgl * math.sin(q) - b_visc * qd) / J


@pytest.mark.parametrize("case", SIGNED_ZERO_CASES, ids=[str(c) for c in SIGNED_ZERO_CASES])
def test_der_qd_keeps_the_sign_of_zero_of_the_full_expression(plant_native_fmu, case):
    q, qd, tau_dist, mgl, b_visc = case
    J = 0.187
    me = MeInstance(plant_native_fmu)
    try:
        me.initialize(J=J, mgl=mgl, b_visc=b_visc, sea_wn=188.5, sea_delay=0.0, tau_dist=tau_dist)
        dx = me.f(0.0, [q, qd, -0.0, 0.0])
    finally:
        me.free()
    expected = equation_der_qd(q, qd, -0.0, tau_dist, mgl, b_visc, J)
    assert bits(dx[1]) == bits(expected), (dx[1], expected)


def test_the_signed_zero_cases_tell_a_careless_shortcut_apart():
    """Guards against a vacuous check: dropping the zero terms always would change the sign in two cases."""
    careless = [(-0.0 + t) / 0.187 for _, _, t, _, _ in SIGNED_ZERO_CASES]
    full = [equation_der_qd(q, qd, -0.0, t, m, b, 0.187) for q, qd, t, m, b in SIGNED_ZERO_CASES]
    assert sum(bits(a) != bits(b) for a, b in zip(careless, full)) >= 2


def test_controller_without_feed_forward_keeps_the_sign_of_zero(controller_native_fmu, controller_fmu):
    """PD with dq = -0 - +0 = -0 and dqd = -0: feedback k*dq + b*dqd = -0, and -0 + 0*sin(0) = +0 (Python's sum)."""
    expected = 30.0 * (-0.0 - 0.0) + 1.83 * (-0.0 - 0.0) + 0.0 * math.sin(0.0)
    assert bits(expected) == bits(0.0) and bits(30.0 * (-0.0 - 0.0) + 1.83 * (-0.0 - 0.0)) == bits(-0.0)
    for fmu in (controller_native_fmu, controller_fmu):
        c = fmu.instance("zero")
        try:
            c.initialize(law=2, k=30.0, b=1.83, mgl_ff=0.0, wc=0.0, q_des=-0.0, qd_des=-0.0, q=0.0, qd=0.0)
            at_start = c.get("tau")
            c.step(0.0, H)
            after_step = c.get("tau")
        finally:
            c.free()
        assert bits(at_start) == bits(expected) and bits(after_step) == bits(expected), fmu.path.name


@pytest.mark.parametrize("wc", [0.0, 120.0], ids=["filter_off", "filter_on"])
@pytest.mark.parametrize("law", [1, 2, 3], ids=["phd", "pd", "hysteretic"])
def test_native_tau_without_feed_forward_equals_python_bit_for_bit(controller_fmu, controller_native_fmu, law, wc):
    """As test_native_law_is_bit_identical, with mgl_ff = 0 (sin skipped) and signed zeros in the inputs."""
    rng = np.random.default_rng(7000 + 10 * law + int(wc))
    n = 5000
    rows = random_rows(rng, n)
    rows[:, STEPPED.index("mgl_ff")] = np.where(rng.random(n) < 0.5, 0.0, -0.0)
    inputs = rows[:, :4]
    inputs[rng.random((n, 4)) < 0.1] = -0.0
    zero = rng.random(n) < 0.2  # every input a signed zero: the torque sums are zeros
    inputs[zero] = np.where(rng.random((np.count_nonzero(zero), 4)) < 0.5, 0.0, -0.0)
    steps = np.full(n - 1, H)
    python = taus(controller_fmu, law, wc, rows, steps)
    native = taus(controller_native_fmu, law, wc, rows, steps)
    differ = np.flatnonzero(native.view(np.int64) != python.view(np.int64))
    assert differ.size == 0, f"first at row {differ[0]}: native {native[differ[0]]!r} python {python[differ[0]]!r}"
    if wc == 0.0:  # (the low-pass's velocity keeps its history: no zero torques with it)
        assert np.count_nonzero(python == 0.0) > 100, "zero torques were exercised"


def tuned_run(fmu, changes: dict[int, dict], steps: int = 600) -> np.ndarray:
    """Outputs per step of a delayed, noisy plant whose parameters in changes[n] are set before step n."""
    p = fmu.instance("tuned")
    rows = []
    try:
        p.initialize(sea_delay=0.0013, noise_std=1e-4, seed=3, enc_res=1e-4)
        for n in range(steps):
            p.set(tau_cmd=math.sin(0.02 * n), **changes.get(n, {}))
            p.step(n * H, H)
            rows.append([p.get(name) for name in OUTPUTS])
    finally:
        p.free()
    return np.array(rows)


# tunable J, mgl, b_visc changed mid-run: b_visc/J = 2000 rad/s needs 40 substeps per ms instead of 4, then back
TUNED = {150: {"J": 0.005, "b_visc": 10.0}, 300: {"mgl": 4.0}, 450: {"J": 0.187, "b_visc": 0.0, "mgl": 0.0}}


def test_tunable_parameters_changed_mid_run_give_python_outputs_bit_for_bit(plant_fmu, plant_native_fmu):
    python = tuned_run(plant_fmu, TUNED)
    native = tuned_run(plant_native_fmu, TUNED)
    assert not np.array_equal(python, tuned_run(plant_fmu, {})), "the changes change the run"
    differ = np.flatnonzero(np.any(native.view(np.int64) != python.view(np.int64), axis=1))
    assert differ.size == 0, f"first at step {differ[0]}: native {native[differ[0]]} python {python[differ[0]]}"


@pytest.mark.parametrize("fmu_name", ["plant_native_fmu", "controller_native_fmu"])
def test_a_bad_value_set_mid_run_is_refused_at_the_next_step(request, fmu_name):
    """The parameters are checked again after a change, though not at every step (J < 0, k < 0)."""
    fmu = request.getfixturevalue(fmu_name)
    name, bad = ("J", -1.0) if fmu_name.startswith("plant") else ("k", -2.0)
    inst = fmu.instance("bad")
    try:
        inst.initialize()
        for n in range(3):
            inst.step(n * H, H)
        inst.set(**{name: bad})
        with pytest.raises(FMICallException):
            inst.step(3 * H, H)
        assert f"parameter {name} = {bad!r}" in inst.texts(), inst.texts()
    finally:
        inst.free()


def test_model_exchange_derivatives_follow_a_tunable_change(plant_native_fmu):
    me = MeInstance(plant_native_fmu)
    try:
        me.initialize(J=0.5, mgl=0.0, sea_wn=0.0, sea_delay=0.0, tau_cmd=1.0)
        x = [0.3, 0.1, 0.0, 0.0]
        before = me.f(0.0, x)[1]
        me.set(mgl=2.0)
        after = me.f(0.0, x)[1]
    finally:
        me.free()
    assert bits(before) == bits((0.0 + (1.0 + 0.0) - 0.0 * math.sin(0.3) - 0.0 * 0.1) / 0.5)
    assert bits(after) == bits((0.0 + (1.0 + 0.0) - 2.0 * math.sin(0.3) - 0.0 * 0.1) / 0.5)


def noisy_readings(fmu, seeds: list[int], steps: int = 50) -> list[np.ndarray]:
    """q_meas of one run per seed on one instance, reset between the runs (as a sweep reuses it: the binary stays
    loaded, so what it keeps between runs is kept)."""
    p = fmu.instance("seeds")
    runs = []
    try:
        for k, seed in enumerate(seeds):
            if k:
                p.slave.reset()
            p.initialize(noise_std=1e-3, seed=seed)
            values = []
            for n in range(steps):
                p.set(tau_cmd=0.5)
                p.step(n * H, H)
                values.append(p.get("q_meas"))
            runs.append(np.array(values))
    finally:
        p.free()
    return runs


def test_the_seeded_generator_copied_for_a_repeated_seed_draws_pythons_noise(plant_fmu, plant_native_fmu):
    """The C plant keeps the generator of the last seed (python_random.c) and copies it for the next run with that
    seed: seeds repeated, alternated, and -9 (which CPython seeds as 9) draw the Python plant's readings."""
    seeds = [9, 9, 10, 9, -9, 10]
    native = noisy_readings(plant_native_fmu, seeds)
    python = dict(zip(seeds, noisy_readings(plant_fmu, seeds)))
    for seed, readings in zip(seeds, native):
        assert readings.view(np.int64).tolist() == python[seed].view(np.int64).tolist(), seed
    assert not np.array_equal(python[9], python[10]) and np.array_equal(python[9], python[-9])
