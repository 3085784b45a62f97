"""cosim.analysis measurements against analytic responses: 2nd-order step, sinusoids, eq. (19), an LTI FRF."""
import math

import numpy as np
import pytest
from scipy import optimize, signal

from cosim.analysis import complex_stiffness_impedance, describing_function, first_harmonic, h1_frf, step_metrics
from fmu_src.phd_law import hysteretic_torque


def second_order_step(t, zeta, wn):
    wd = wn * math.sqrt(1 - zeta ** 2)
    return 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))


@pytest.mark.parametrize("zeta,wn", [(0.2, 4.0), (0.4, 12.0), (0.6, 1.8)])
def test_step_metrics_of_the_analytic_second_order_response(zeta, wn):
    dt = 1e-5
    t = np.arange(0, 12.0 / (zeta * wn), dt)
    m = step_metrics(t, 0.3 + 2.0 * second_order_step(t, zeta, wn), target=2.3, start=0.3)
    wd = wn * math.sqrt(1 - zeta ** 2)
    assert m.overshoot_pct == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)), abs=1e-6)
    assert m.peak_time == pytest.approx(math.pi / wd, abs=dt)
    assert m.damped_frequency == pytest.approx(wd, rel=1e-6)
    # settling: the last time |x - 1| = 2 %, found by root bracketing on the analytic function
    g = lambda s: abs(second_order_step(np.array([s]), zeta, wn)[0] - 1.0) - 0.02  # noqa: E731
    coarse = np.arange(0, t[-1], 1e-3)
    values = np.array([g(s) for s in coarse])
    last = np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0][-1]
    exact = optimize.brentq(g, coarse[last], coarse[last + 1], xtol=1e-12)
    assert m.settling_time == pytest.approx(exact, abs=2 * dt)


def test_unsettled_response_has_no_settling_time():
    t = np.linspace(0, 10, 1001)
    assert step_metrics(t, 1 - np.cos(2 * t), target=1.0).settling_time is None


def test_first_harmonic_of_a_shifted_sinusoid_with_harmonics():
    w, n = 7.0, 4000
    t = np.arange(n) * (3 * 2 * np.pi / w) / n  # three periods
    y = 1.5 * np.cos(w * t + 0.4) + 0.3 * np.cos(3 * w * t) + 2.0
    assert first_harmonic(t, y, w) == pytest.approx(1.5 * np.exp(0.4j), abs=1e-12)
    with pytest.raises(ValueError, match="whole number"):
        first_harmonic(t[:-500], y[:-500], w)


def test_describing_function_of_eq3_is_complex_stiffness():
    k, beta, a, w = 52.79, 0.76, 0.2, 10.0
    n = 20000
    t = (np.arange(n) + 0.5) * (2 * np.pi / w) / n
    q, qd = a * np.cos(w * t), -a * w * np.sin(w * t)
    tau = np.array([hysteretic_torque(x, v, k, beta) for x, v in zip(q, qd)])
    assert describing_function(t, q, tau, w) == pytest.approx(k * (1 + 2j * beta / np.pi), rel=1e-4)
    assert complex_stiffness_impedance(w, k, beta, 0.187) == pytest.approx(-0.187 * w ** 2 + k + 2j * k * beta / np.pi)


def test_h1_recovers_a_known_lti_frequency_response():
    fs, wn, zeta = 1000.0, 60.0, 0.3
    a = np.array([[0.0, 1.0], [-wn ** 2, -2 * zeta * wn]])
    discrete = signal.cont2discrete((a, np.array([[0.0], [wn ** 2]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))),
                                    1 / fs, method="zoh")
    u = np.random.default_rng(0).normal(size=200_000)
    _, y, _ = signal.dlsim(discrete[:4] + (1 / fs,), u)
    omega, h, coherence = h1_frf(u, y[:, 0], fs, nperseg=4096)
    num, den = signal.ss2tf(*discrete[:4])
    _, exact = signal.freqz(num[0], den, worN=omega / fs)
    band = (omega > 5) & (omega < 300)
    assert np.all(coherence[band] > 0.99)
    assert np.max(np.abs(h[band] / exact[band] - 1)) < 0.02
