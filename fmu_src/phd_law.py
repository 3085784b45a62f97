"""Joint-impedance control laws of Brissonneau et al., "Biologically-Inspired Impedance Control with Hysteretic
Damping": PHD (eq. 20/22), PD (eq. 23) and Reid's ideal hysteretic spring (eq. 3), plus what a real joint
controller wraps around them: a 2nd-order low-pass on the measured velocity, gravity feed-forward and torque
saturation.

This module is the single source of truth for these equations. It uses the Python standard library only, because
it is bundled inside PHDController.fmu and must run in any host that has a Python 3 interpreter; the analysis and
the reference models import the same file.

Signs: dq = q_des - q [rad], dqd = qd_des - qd [rad/s]; tau [N.m] is the torque commanded to the joint.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

LAW_PHD = 1
LAW_PD = 2
LAW_HYSTERETIC = 3
LAW_NAMES = {LAW_PHD: "PHD (eq. 20)", LAW_PD: "PD (eq. 23)", LAW_HYSTERETIC: "ideal hysteretic (eq. 3)"}

FILTER_ZETA = 1.0 / math.sqrt(2.0)
"""Damping ratio of the velocity low-pass (Butterworth)."""


def phd_torque(dq: float, dqd: float, k: float, beta: float, delta: float, nu: float) -> float:
    """Eq. (20): k*dq + (k*beta*|dq| + nu) * dqd / (|dqd| + delta)  [N.m]; needs delta > 0 or dqd != 0."""
    return k * dq + (k * beta * abs(dq) + nu) * dqd / (abs(dqd) + delta)


def hysteretic_torque(dq: float, dqd: float, k: float, beta: float) -> float:
    """Eq. (3): k*(dq + |dq|*sign(dqd)*beta)  [N.m], with sign(0) = 0."""
    sign = 1.0 if dqd > 0.0 else (-1.0 if dqd < 0.0 else 0.0)
    return k * (dq + abs(dq) * sign * beta)


def pd_torque(dq: float, dqd: float, k: float, b: float) -> float:
    """Eq. (23): k*dq + b*dqd  [N.m]."""
    return k * dq + b * dqd


class ParameterError(ValueError):
    """A controller parameter is outside its allowed range; the message names variable, value and range."""


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of PHDController.fmu; defaults are Table I row F.1 with the PHD law.

    law: 1 = PHD eq. (20), 2 = PD eq. (23), 3 = ideal hysteretic eq. (3)
    k [N.m/rad], beta [1], delta [rad/s], nu [N.m]: PHD / hysteretic gains (k is also the PD stiffness)
    b [N.m.s/rad]: PD damping
    wc [rad/s]: cut-off of the velocity low-pass, 0 = off
    tau_max [N.m]: symmetric torque limit, 0 = none
    mgl_ff [N.m]: gravity feed-forward gain, tau_FF = mgl_ff*sin(q)
    """

    law: int = LAW_PHD
    k: float = 52.79
    beta: float = 0.76
    delta: float = 0.314
    nu: float = 0.1
    b: float = 0.0
    wc: float = 0.0
    tau_max: float = 0.0
    mgl_ff: float = 0.0

    def problems(self) -> list[str]:
        """Every reason these parameters are refused, one sentence each; empty when they are valid."""
        found = [f"parameter {f.name} = {getattr(self, f.name)!r} is not finite; it must be a finite number"
                 for f in fields(self) if not math.isfinite(getattr(self, f.name))]
        if found:
            return found
        if self.law not in LAW_NAMES:
            found.append(f"parameter law = {self.law!r} is not allowed; it must be 1 (PHD), 2 (PD) or 3 (hysteretic)")
        for name in ("k", "delta", "nu", "b", "wc", "tau_max"):
            value = getattr(self, name)
            if value < 0.0:
                found.append(f"parameter {name} = {value!r} is negative; it must be >= 0")
        if not 0.0 <= self.beta < 1.0:
            found.append(f"parameter beta = {self.beta!r} is outside the allowed range 0 <= beta < 1")
        if self.law == LAW_PHD and self.delta == 0.0:
            found.append("parameter delta = 0.0 is not allowed with law = 1 (PHD, eq. 20 divides by |dqd| + delta);"
                         " it must be > 0")
        return found

    def check(self) -> "ControllerParams":
        """Return self, or raise ParameterError naming every offending variable, its value and the allowed range."""
        found = self.problems()
        if found:
            raise ParameterError("; ".join(found))
        return self


def feedback_torque(p: ControllerParams, dq: float, dqd: float) -> float:
    """tau_FB [N.m] of the selected law for the errors dq [rad], dqd [rad/s]."""
    if p.law == LAW_PHD:
        return phd_torque(dq, dqd, p.k, p.beta, p.delta, p.nu)
    if p.law == LAW_PD:
        return pd_torque(dq, dqd, p.k, p.b)
    return hysteretic_torque(dq, dqd, p.k, p.beta)


def controller_torque(p: ControllerParams, q_des: float, qd_des: float, q: float, qd: float) -> float:
    """Commanded torque [N.m]: feedback law + mgl_ff*sin(q), clipped to +-tau_max when tau_max > 0.

    qd [rad/s] is the velocity the law sees (already filtered when the low-pass is on).
    """
    dq, dqd, law = q_des - q, qd_des - qd, p.law  # feedback_torque inlined: one call less per step
    if law == LAW_PHD:
        feedback = phd_torque(dq, dqd, p.k, p.beta, p.delta, p.nu)
    elif law == LAW_PD:
        feedback = pd_torque(dq, dqd, p.k, p.b)
    else:
        feedback = hysteretic_torque(dq, dqd, p.k, p.beta)
    tau = feedback + p.mgl_ff * math.sin(q)
    if p.tau_max > 0.0:
        tau = min(p.tau_max, max(-p.tau_max, tau))
    return tau


@dataclass(frozen=True)
class FilterStep:
    """Exact zero-order-hold discretisation of y'' = wc^2 (u - y) - 2 zeta wc y' over one step h [s].

    With e = (y - u, y'), e(t + h) = Phi e(t); the four entries of Phi are stored.
    """

    p11: float
    p12: float
    p21: float
    p22: float

    @classmethod
    def exact(cls, wc: float, h: float) -> "FilterStep":
        """Phi = exp(A h) in closed form for the underdamped poles -sigma +- j*wd (wc > 0 [rad/s], h > 0 [s])."""
        sigma = FILTER_ZETA * wc
        wd = wc * math.sqrt(1.0 - FILTER_ZETA * FILTER_ZETA)
        decay = math.exp(-sigma * h)
        c, s = math.cos(wd * h), math.sin(wd * h)
        return cls(decay * (c + s * sigma / wd), decay * s / wd,
                   -decay * s * wc * wc / wd, decay * (c - s * sigma / wd))

    def advance(self, y: float, yd: float, u: float) -> tuple[float, float]:
        """State (y [rad/s], y' [rad/s^2]) one step later, with the input u [rad/s] held over the step."""
        e = y - u
        return u + self.p11 * e + self.p12 * yd, self.p21 * e + self.p22 * yd
