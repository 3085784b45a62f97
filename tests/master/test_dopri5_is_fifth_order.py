"""dopri5's step against closed forms: one step of x' = x from x = 1 has local error e^h - x_h that falls as
h^6 (a 5th-order solution), its error estimate as h^5 (the embedded 4th-order pair), and solutions polynomial
up to degree 5 in t are exact (to rounding); the case that must fail: one Butcher coefficient changed breaks it."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.master.integrators import dopri5

pytestmark = pytest.mark.timeout(60)


def growth(h: float, step=dopri5.dopri_step) -> tuple[float, float]:
    x, estimate = step(lambda t, x: x, 0.0, np.array([1.0]), h)
    return abs(math.exp(h) - x[0]), abs(estimate[0])


def orders(step=dopri5.dopri_step) -> tuple[float, float]:
    (e1, d1), (e2, d2) = growth(0.2, step), growth(0.1, step)
    return math.log2(e1 / e2), math.log2(d1 / d2)


def test_the_local_error_is_of_order_six_and_its_estimate_of_order_five():
    local, estimate = orders()
    assert local == pytest.approx(6.0, abs=0.3) and estimate == pytest.approx(5.0, abs=0.3)


@pytest.mark.parametrize("degree", range(5))
def test_solutions_polynomial_up_to_degree_five_are_exact(degree):
    f = lambda t, x: np.array([(degree + 1) * t ** degree])  # noqa: E731 - x = t^(degree + 1)
    x, _ = dopri5.dopri_step(f, 0.3, np.array([0.3 ** (degree + 1)]), 0.7)
    assert x[0] == pytest.approx(1.0, rel=1e-14, abs=1e-14)


def test_a_changed_coefficient_breaks_the_order(monkeypatch):
    wrong = list(dopri5.B)
    wrong[2] += 1e-3
    wrong[3] -= 1e-3  # the weights still sum to one: consistency kept, order lost
    monkeypatch.setattr(dopri5, "B", tuple(wrong))
    local, _ = orders()
    assert local < 5.0
