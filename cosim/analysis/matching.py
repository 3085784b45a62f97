"""Step-response predictions of the paper, eqs. (4)-(13): PHD's two stiffnesses, overshoot and damped frequency,
and matching PHD gains to a PD controller.

A PD controller (k_PD [N.m/rad], b_PD [N.m.s/rad]) on an inertia m [kg.m2] has the damping ratio
zeta = b_PD / (2 sqrt(k_PD m)). The PHD controller with beta from eq. (12) and k_PHD from eq. (13) has the same
percentage overshoot (eq. 6 = eq. 11) and damped natural frequency (eq. 10 = eq. 11) at that inertia; its overshoot
does not depend on m at all.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass


def pd_damping_ratio(k_pd: float, b_pd: float, inertia: float) -> float:
    """zeta = b_PD / (2 sqrt(k_PD m)) [1]."""
    return b_pd / (2.0 * math.sqrt(k_pd * inertia))


def pd_overshoot_pct(zeta: float) -> float:
    """Eq. (11): 100 exp(-zeta pi / sqrt(1 - zeta^2)) [%], for 0 <= zeta < 1."""
    return 100.0 * math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))


def pd_damped_frequency(k_pd: float, zeta: float, inertia: float) -> float:
    """Eq. (11): sqrt(k_PD / m (1 - zeta^2)) [rad/s]."""
    return math.sqrt(k_pd / inertia * (1.0 - zeta * zeta))


def phd_stiffnesses(k_phd: float, beta: float) -> tuple[float, float]:
    """Eq. (4): (k1, k2) = (k (1 - beta), k (1 + beta)) [N.m/rad], the proactive and reactive stiffness."""
    return k_phd * (1.0 - beta), k_phd * (1.0 + beta)


def phd_peak_ratio(k1: float, k2: float) -> float:
    """Eq. (5): |q2| / |q1| = sqrt(k1 / k2) between successive peaks (energy conservation)."""
    return math.sqrt(k1 / k2)


def phd_damped_frequency_from_stiffnesses(k1: float, k2: float, inertia: float) -> float:
    """Eqs. (8)-(9): 2 w1 w2 / (w1 + w2) with w1,2 = sqrt(k1,2 / m) [rad/s]."""
    w1, w2 = math.sqrt(k1 / inertia), math.sqrt(k2 / inertia)
    return 2.0 * w1 * w2 / (w1 + w2)


def phd_overshoot_pct(beta: float) -> float:
    """Eq. (6): 100 sqrt((1 - beta) / (1 + beta)) [%], independent of the inertia."""
    return 100.0 * math.sqrt((1.0 - beta) / (1.0 + beta))


def phd_damped_frequency(k_phd: float, beta: float, inertia: float) -> float:
    """Eq. (10): sqrt(k_PHD / m * 2 (1 - beta^2) / (1 + sqrt(1 - beta^2))) [rad/s]."""
    root = math.sqrt(1.0 - beta * beta)
    return math.sqrt(k_phd / inertia * 2.0 * (1.0 - beta * beta) / (1.0 + root))


def beta_matching_overshoot(zeta: float) -> float:
    """Eq. (12): beta = (1 - e^(-2x)) / (1 + e^(-2x)) = tanh(x), x = pi zeta / sqrt(1 - zeta^2)."""
    return math.tanh(math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


def k_phd_matching_frequency(k_pd: float, zeta: float, beta: float) -> float:
    """Eq. (13): k_PHD = k_PD (1 - zeta^2) (1 + sqrt(1 - beta^2)) / (2 (1 - beta^2)) [N.m/rad]."""
    return k_pd * (1.0 - zeta * zeta) * (1.0 + math.sqrt(1.0 - beta * beta)) / (2.0 * (1.0 - beta * beta))


@dataclass(frozen=True)
class Match:
    """PHD gains matched to a PD controller at one inertia, with the predictions both share there."""

    k_pd: float
    b_pd: float
    inertia: float
    zeta: float
    beta: float
    k_phd: float
    overshoot_pct: float
    damped_frequency: float

    def as_dict(self) -> dict:
        return asdict(self)


def match_pd(k_pd: float, b_pd: float, inertia: float) -> Match:
    """PHD (beta, k_PHD) with the overshoot and damped frequency of PD (k_pd, b_pd) on `inertia`.

    Raises ValueError naming the offending argument when the PD controller is not underdamped or the numbers are
    not positive and finite.
    """
    for name, value in (("k_pd", k_pd), ("inertia", inertia)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} is not allowed; it must be a finite number > 0")
    if not (math.isfinite(b_pd) and b_pd > 0.0):
        raise ValueError(f"b_pd = {b_pd!r} is not allowed; it must be a finite number > 0")
    zeta = pd_damping_ratio(k_pd, b_pd, inertia)
    if zeta >= 1.0:
        raise ValueError(f"b_pd = {b_pd!r} gives zeta = {zeta:.4g} >= 1: the PD response does not overshoot, so "
                         f"there is nothing to match; b_pd must be < {2.0 * math.sqrt(k_pd * inertia):.6g}")
    beta = beta_matching_overshoot(zeta)
    if beta >= 1.0:
        raise ValueError(f"b_pd = {b_pd!r} gives zeta = {zeta:.6g}, for which beta rounds to 1 in double precision")
    k_phd = k_phd_matching_frequency(k_pd, zeta, beta)
    return Match(k_pd, b_pd, inertia, zeta, beta, k_phd,
                 phd_overshoot_pct(beta), phd_damped_frequency(k_phd, beta, inertia))
