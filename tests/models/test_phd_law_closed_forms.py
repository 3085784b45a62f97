"""The control laws of fmu_src/phd_law.py against the paper's closed forms (eqs. 3, 19, 20, 23)."""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from fmu_src.phd_law import (ControllerParams, FILTER_ZETA, FilterStep, controller_torque, hysteretic_torque,
                             pd_torque, phd_torque)

K, BETA = 52.79, 0.76


def describing_function(law, a: float, w: float, samples: int = 4096) -> complex:
    """Eq. (15): (w / (a pi)) * integral over one period of tau(t) e^(-j w t), q = a cos(w t), midpoint rule.

    The midpoints never fall on the switching instants (w t = 0, pi), where eq. (3) jumps.
    """
    t = (np.arange(samples) + 0.5) * (2.0 * np.pi / w) / samples
    q, qd = a * np.cos(w * t), -a * w * np.sin(w * t)
    tau = np.array([law(qi, qdi) for qi, qdi in zip(q, qd)])
    return complex(np.sum(tau * np.exp(-1j * w * t)) * (2.0 * np.pi / w) / samples * w / (a * np.pi))


@pytest.mark.parametrize("a", [1e-3, 0.2, 5.0])
@pytest.mark.parametrize("w", [0.5, 4.0, 40.0])
def test_hysteretic_describing_function_is_complex_stiffness(a, w):
    """Eq. (19): k (1 + 2j beta / pi) for every amplitude and frequency."""
    df = describing_function(lambda q, qd: hysteretic_torque(q, qd, K, BETA), a, w)
    expected = K * (1.0 + 2j * BETA / math.pi)
    assert abs(df - expected) / abs(expected) < 1e-4, (a, w, df, expected)


@pytest.mark.parametrize("a", [0.05, 1.0])
def test_phd_with_nu_and_no_delta_adds_coulomb_term(a):
    """With delta = 0 eq. (20) is eq. (3) plus nu*sign(qd): k (1 + 2j beta/pi) + 4j nu / (pi a)."""
    nu = 0.3
    df = describing_function(lambda q, qd: phd_torque(q, qd, K, BETA, 0.0, nu), a, 7.0)
    expected = K * (1.0 + 2j * BETA / math.pi) + 4j * nu / (math.pi * a)
    assert abs(df - expected) / abs(expected) < 1e-4, (df, expected)


def test_phd_tends_to_hysteretic_as_delta_and_nu_vanish():
    rng = np.random.default_rng(1)
    points = rng.uniform(-2.0, 2.0, size=(200, 2))
    gaps = []
    for smallness in (1e-2, 1e-4, 1e-6, 1e-9):
        gaps.append(max(abs(phd_torque(dq, dqd, K, BETA, smallness, smallness) - hysteretic_torque(dq, dqd, K, BETA))
                        for dq, dqd in points if abs(dqd) > 1e-3))
    assert all(later < earlier for earlier, later in zip(gaps, gaps[1:])), gaps
    assert gaps[-1] < 1e-4, gaps
    df_gap = [abs(describing_function(lambda q, qd: phd_torque(q, qd, K, BETA, d, d), 0.5, 10.0)
                  - K * (1.0 + 2j * BETA / math.pi)) for d in (1e-1, 1e-3, 1e-5)]
    assert df_gap[0] > df_gap[1] > df_gap[2] and df_gap[2] / K < 1e-3, df_gap


def test_hysteretic_uses_reactive_and_proactive_stiffness():
    """Eq. (4): slope k(1 + beta) moving away from equilibrium, k(1 - beta) moving back, k at rest."""
    assert hysteretic_torque(0.5, 1.0, K, BETA) == pytest.approx(K * (1 + BETA) * 0.5, rel=1e-15)
    assert hysteretic_torque(0.5, -1.0, K, BETA) == pytest.approx(K * (1 - BETA) * 0.5, rel=1e-15)
    assert hysteretic_torque(-0.5, -1.0, K, BETA) == pytest.approx(-K * (1 + BETA) * 0.5, rel=1e-15)
    assert hysteretic_torque(0.5, 0.0, K, BETA) == K * 0.5


def test_pd_is_exact():
    for dq, dqd in [(0.1, -2.0), (-3.0, 0.5), (0.0, 0.0)]:
        assert pd_torque(dq, dqd, 1000.0, 89.44) == 1000.0 * dq + 89.44 * dqd


def test_controller_adds_feed_forward_then_saturates():
    p = ControllerParams(law=2, k=10.0, b=1.0, mgl_ff=3.0, tau_max=0.0)
    q = 0.4
    assert controller_torque(p, 1.0, 0.5, q, 0.1) == pytest.approx(10.0 * 0.6 + 1.0 * 0.4 + 3.0 * math.sin(q), 1e-15)
    clipped = ControllerParams(law=2, k=10.0, b=1.0, mgl_ff=3.0, tau_max=2.5)
    assert controller_torque(clipped, 1.0, 0.5, q, 0.1) == 2.5
    assert controller_torque(clipped, -1.0, 0.5, q, 0.1) == -2.5


@pytest.mark.parametrize("wc,h", [(120.0, 1e-3), (120.0, 5e-2), (3.0, 1e-4)])
def test_filter_step_is_the_matrix_exponential(wc, h):
    a = np.array([[0.0, 1.0], [-wc * wc, -2.0 * FILTER_ZETA * wc]])
    phi = expm(a * h)
    f = FilterStep.exact(wc, h)
    assert np.allclose([[f.p11, f.p12], [f.p21, f.p22]], phi, rtol=1e-12, atol=1e-12 * np.abs(phi).max())


def test_filter_step_response_is_the_analytic_second_order_response():
    wc, h = 120.0, 1e-3
    sigma, wd = FILTER_ZETA * wc, wc * math.sqrt(1 - FILTER_ZETA ** 2)
    f, y, yd = FilterStep.exact(wc, h), 0.0, 0.0
    for n in range(1, 101):
        y, yd = f.advance(y, yd, 1.0)
        t = n * h
        exact = 1.0 - math.exp(-sigma * t) * (math.cos(wd * t) + sigma / wd * math.sin(wd * t))
        assert y == pytest.approx(exact, abs=1e-13), n
