"""The C twin of PHDController gives the pythonfmu FMU's tau bit for bit: 10^5 random input and parameter vectors
per law, with the velocity low-pass off and on (then the filter's history and random step sizes matter too)."""
from __future__ import annotations

import numpy as np
import pytest

N_VECTORS = 100_000
STEPPED = ("q_des", "qd_des", "q", "qd", "k", "beta", "delta", "nu", "b", "tau_max", "mgl_ff")


def random_rows(rng: np.random.Generator, n: int) -> np.ndarray:
    """Columns of STEPPED: inputs over six decades with exact zeros and equal pairs, parameters in range."""
    scale = 10.0 ** rng.integers(-3, 3, size=(n, 4))
    inputs = rng.normal(size=(n, 4)) * scale
    inputs[rng.random((n, 4)) < 0.05] = 0.0
    same = rng.random(n) < 0.05
    inputs[same, 2] = inputs[same, 0]  # dq = 0 exactly
    params = np.column_stack([
        rng.uniform(0.0, 2000.0, n), rng.uniform(0.0, 1.0, n), rng.uniform(1e-3, 2.0, n),
        np.where(rng.random(n) < 0.2, 0.0, rng.uniform(0.0, 5.0, n)), rng.uniform(0.0, 50.0, n),
        np.where(rng.random(n) < 0.5, 0.0, rng.uniform(0.1, 50.0, n)), rng.normal(0.0, 5.0, n)])
    return np.column_stack([inputs, params])


def taus(fmu, law: int, wc: float, rows: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """tau after initialization on rows[0], then after each step k with rows[k] set before it."""
    instance = fmu.instance(f"law{law}")
    slave = instance.slave
    vrs = [fmu.vr[name] for name in STEPPED]
    tau = [fmu.vr["tau"]]
    try:
        instance.initialize(law=law, wc=wc, **dict(zip(STEPPED, rows[0])))
        out = [slave.getReal(tau)[0]]
        t = 0.0
        for row, h in zip(rows[1:], steps):
            slave.setReal(vrs, row.tolist())
            slave.doStep(t, h)
            out.append(slave.getReal(tau)[0])
            t += h
    finally:
        instance.free()
    return np.array(out)


def assert_bits_equal(native: np.ndarray, python: np.ndarray, what: str) -> None:
    differ = np.flatnonzero(native.view(np.int64) != python.view(np.int64))
    assert differ.size == 0, (f"{what}: {differ.size} of {native.size} values differ, first at row {differ[0]}: "
                              f"native {native[differ[0]]!r} python {python[differ[0]]!r}")


@pytest.mark.slow
@pytest.mark.parametrize("wc", [0.0, 120.0], ids=["filter_off", "filter_on"])
@pytest.mark.parametrize("law", [1, 2, 3], ids=["phd", "pd", "hysteretic"])
def test_native_tau_equals_python_tau_bit_for_bit(controller_fmu, controller_native_fmu, law, wc):
    rng = np.random.default_rng(1000 * law + int(wc))
    rows = random_rows(rng, N_VECTORS)
    steps = np.where(rng.random(N_VECTORS - 1) < 0.9, 1e-3, rng.uniform(1e-4, 1e-2, N_VECTORS - 1))
    python = taus(controller_fmu, law, wc, rows, steps)
    native = taus(controller_native_fmu, law, wc, rows, steps)
    assert np.all(np.isfinite(python)) and np.unique(python).size > N_VECTORS // 2  # the vectors are varied
    assert np.any((rows[:, 9] > 0.0) & (np.abs(python) == rows[:, 9]))  # saturation was exercised
    assert_bits_equal(native, python, f"law {law}, wc {wc}")


def test_a_one_ulp_difference_is_caught(controller_native_fmu):
    """The comparison is strict: tau of a nudged input differs (guards against a vacuous check)."""
    rows = random_rows(np.random.default_rng(7), 50)
    steps = np.full(49, 1e-3)
    nudged = rows.copy()
    nudged[25, 0] = np.nextafter(nudged[25, 0], np.inf)
    with pytest.raises(AssertionError, match="differ"):
        assert_bits_equal(taus(controller_native_fmu, 2, 0.0, nudged, steps),
                          taus(controller_native_fmu, 2, 0.0, rows, steps), "nudged")
