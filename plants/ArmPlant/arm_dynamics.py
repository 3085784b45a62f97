"""ArmPlant equations (standard library only; bundled inside ArmPlant.fmu and imported by the tests).

    J*qdd = tau_act + tau_dist - mgl*sin(q) - b_visc*qd                      arm, q = 0 hanging down
    tau_act'' = sea_wn^2*(u_d - tau_act) - 2*sea_zeta*sea_wn*tau_act'        actuator torque loop (sea_wn > 0)
    tau_act = u_d                                                            ideal actuator (sea_wn = 0)
    u_d(t) = tau_cmd(t - sea_delay)                                          transport delay

Units: q [rad], qd [rad/s], torques [N.m], J [kg.m2], mgl [N.m], b_visc [N.m.s/rad], sea_wn [rad/s], times [s].
The inputs are held over each communication step, so u_d is piecewise constant: the delay line stores its switch
instants and the integrator splits a step there, which makes the delay exact for any delay and any step.
"""
from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass, fields
from functools import cached_property

RK4_PHASE_PER_SUBSTEP = 0.05
"""Largest |lambda|*h of an RK4 substep [rad]: global error ~ 1e-8 relative per radian of the fastest mode."""


MAX_SUBSTEPS = 10_000
"""Most RK4 substeps per integrated piece of a communication step; parameters that need more (a stiff actuator
loop, a huge gravity torque on a small inertia) are refused at that doStep, naming the value, instead of running
for minutes. With |lambda|*h <= 0.05 this allows |lambda| up to 5e5 rad/s at a 1 ms step."""


class PlantParameterError(ValueError):
    """A plant parameter is outside its allowed range; the message names variable, value and range."""


@dataclass(frozen=True)
class PlantParams:
    """Parameters of ArmPlant.fmu. Defaults: the paper's 0.187 kg.m2 arm, a 30 Hz / zeta 0.7 torque loop, 1 ms delay."""

    J: float = 0.187
    mgl: float = 0.0
    b_visc: float = 0.0
    sea_wn: float = 188.5
    sea_zeta: float = 0.7
    sea_delay: float = 0.001
    q0: float = 0.0
    qd0: float = 0.0
    enc_res: float = 0.0
    noise_std: float = 0.0
    seed: int = 0
    sample_period: float = 0.001
    """Encoder sample period [s] of the model-exchange interface (ArmPlant_native.fmu; > 0 when the encoder is on);
    co-simulation ignores it: there the encoder samples at every communication point."""

    def problems(self) -> list[str]:
        """Every reason these parameters are refused, one sentence each; empty when they are valid."""
        found = [f"parameter {f.name} = {getattr(self, f.name)!r} is not finite; it must be a finite number"
                 for f in fields(self) if not math.isfinite(getattr(self, f.name))]
        if found:
            return found
        if self.J <= 0.0:
            found.append(f"parameter J = {self.J!r} is not allowed; the inertia must be > 0")
        for name in ("b_visc", "sea_wn", "sea_delay", "enc_res", "noise_std"):
            value = getattr(self, name)
            if value < 0.0:
                found.append(f"parameter {name} = {value!r} is negative; it must be >= 0")
        if self.sea_wn > 0.0 and self.sea_zeta <= 0.0:
            found.append(f"parameter sea_zeta = {self.sea_zeta!r} is not allowed with sea_wn > 0; it must be > 0")
        return found

    def check(self) -> "PlantParams":
        found = self.problems()
        if found:
            raise PlantParameterError("; ".join(found))
        return self

    def fastest_rate(self) -> float:
        """Largest modulus of the open-loop eigenvalues [rad/s] (bounded above), for choosing RK4 substeps."""
        rates = [math.sqrt(abs(self.mgl) / self.J), self.b_visc / self.J]
        if self.sea_wn > 0.0:
            zeta = self.sea_zeta
            rates.append(self.sea_wn * (zeta + math.sqrt(zeta * zeta - 1.0) if zeta > 1.0 else 1.0))
        return max(rates)

    def stiffest(self) -> str:
        """The parameter(s) behind fastest_rate(), with their values, for messages."""
        rates = [(math.sqrt(abs(self.mgl) / self.J), f"mgl = {self.mgl!r} N.m with J = {self.J!r} kg.m2"),
                 (self.b_visc / self.J, f"b_visc = {self.b_visc!r} N.m.s/rad with J = {self.J!r} kg.m2")]
        if self.sea_wn > 0.0:
            rates.append((self.fastest_rate() if self.fastest_rate() > max(r for r, _ in rates) else 0.0,
                          f"sea_wn = {self.sea_wn!r} rad/s (sea_zeta = {self.sea_zeta!r})"))
        return max(rates, key=lambda pair: pair[0])[1]

    def substeps(self, duration: float) -> int:
        """RK4 substeps for `duration` [s]; PlantParameterError when more than MAX_SUBSTEPS are needed."""
        pieces = duration / self.max_substep
        if pieces > MAX_SUBSTEPS:
            raise PlantParameterError(
                f"{self.stiffest()} makes the plant's fastest mode {self.fastest_rate():.3g} rad/s, which needs "
                f"{math.ceil(pieces):.3g} RK4 substeps in a {duration!r} s step; at most {MAX_SUBSTEPS} are allowed: "
                "lower that value or the communication step")
        return max(1, math.ceil(pieces - 1e-9))

    @cached_property
    def rk4_constants(self) -> tuple:
        """(sea_wn^2 [rad2/s2], 2*sea_zeta*sea_wn [rad/s], J, mgl, b_visc): rk4_step's constants, by its expressions."""
        return self.sea_wn * self.sea_wn, 2.0 * self.sea_zeta * self.sea_wn, self.J, self.mgl, self.b_visc

    @cached_property
    def max_substep(self) -> float:
        """Longest RK4 substep [s] (computed once per parameter set)."""
        rate = self.fastest_rate()
        return RK4_PHASE_PER_SUBSTEP / rate if rate > 0.0 else math.inf


State = tuple  # (q [rad], qd [rad/s], tau_act [N.m], tau_act' [N.m/s])


def derivatives(p: PlantParams, x: State, u_d: float, tau_dist: float) -> State:
    q, qd, tau_act, tau_act_rate = x
    if p.sea_wn > 0.0:
        torque = tau_act
        tau_act_acc = p.sea_wn * p.sea_wn * (u_d - tau_act) - 2.0 * p.sea_zeta * p.sea_wn * tau_act_rate
    else:
        torque, tau_act_rate, tau_act_acc = u_d, 0.0, 0.0
    qdd = (torque + tau_dist - p.mgl * math.sin(q) - p.b_visc * qd) / p.J
    return qd, qdd, tau_act_rate, tau_act_acc


def rk4_step(p: PlantParams, x: State, u_d: float, tau_dist: float, h: float) -> State:
    """One classical Runge-Kutta step of length h [s] with constant inputs (derivatives() unrolled for speed)."""
    q, qd, ta, tr = x
    wn2, c, J, mgl, b, sea = p.sea_wn * p.sea_wn, 2.0 * p.sea_zeta * p.sea_wn, p.J, p.mgl, p.b_visc, p.sea_wn > 0.0
    sin = math.sin
    h2 = 0.5 * h
    drive = tau_dist if sea else u_d + tau_dist
    k1q, k1v = qd, ((ta if sea else 0.0) + drive - mgl * sin(q) - b * qd) / J
    k1t, k1r = (tr, wn2 * (u_d - ta) - c * tr) if sea else (0.0, 0.0)
    q2, v2, t2, r2 = q + h2 * k1q, qd + h2 * k1v, ta + h2 * k1t, tr + h2 * k1r
    k2q, k2v = v2, ((t2 if sea else 0.0) + drive - mgl * sin(q2) - b * v2) / J
    k2t, k2r = (r2, wn2 * (u_d - t2) - c * r2) if sea else (0.0, 0.0)
    q3, v3, t3, r3 = q + h2 * k2q, qd + h2 * k2v, ta + h2 * k2t, tr + h2 * k2r
    k3q, k3v = v3, ((t3 if sea else 0.0) + drive - mgl * sin(q3) - b * v3) / J
    k3t, k3r = (r3, wn2 * (u_d - t3) - c * r3) if sea else (0.0, 0.0)
    q4, v4, t4, r4 = q + h * k3q, qd + h * k3v, ta + h * k3t, tr + h * k3r
    k4q, k4v = v4, ((t4 if sea else 0.0) + drive - mgl * sin(q4) - b * v4) / J
    k4t, k4r = (r4, wn2 * (u_d - t4) - c * r4) if sea else (0.0, 0.0)
    h6 = h / 6.0
    return (q + h6 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q), qd + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
            ta + h6 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t), tr + h6 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r))


def integrate(p: PlantParams, x: State, u_d: float, tau_dist: float, duration: float) -> State:
    """x after `duration` [s] with constant inputs, in equal RK4 substeps no longer than p.max_substep: n times
    rk4_step, bit for bit (its stages unrolled on local floats, the constants taken once per parameter set)."""
    if duration <= 0.0:
        return x
    n = p.substeps(duration)
    h = duration / n
    if p.sea_wn > 0.0:
        return _rk4_actuated(p.rk4_constants, x, u_d, tau_dist, h, n)
    return _rk4_ideal(p.rk4_constants, x, u_d, tau_dist, h, n)


def _rk4_actuated(constants: tuple, x: State, u_d: float, tau_dist: float, h: float, n: int) -> State:
    """n rk4_step's of h [s] with the actuator loop (sea_wn > 0): the same operations in the same order."""
    wn2, c, J, mgl, b = constants
    sin = math.sin
    q, qd, ta, tr = x
    h2 = 0.5 * h
    h6 = h / 6.0
    for _ in range(n):  # one assignment per stage value: no tuples built in the loop
        k1v = (ta + tau_dist - mgl * sin(q) - b * qd) / J
        k1r = wn2 * (u_d - ta) - c * tr
        q2 = q + h2 * qd
        v2 = qd + h2 * k1v
        t2 = ta + h2 * tr
        r2 = tr + h2 * k1r
        k2v = (t2 + tau_dist - mgl * sin(q2) - b * v2) / J
        k2r = wn2 * (u_d - t2) - c * r2
        q3 = q + h2 * v2
        v3 = qd + h2 * k2v
        t3 = ta + h2 * r2
        r3 = tr + h2 * k2r
        k3v = (t3 + tau_dist - mgl * sin(q3) - b * v3) / J
        k3r = wn2 * (u_d - t3) - c * r3
        q4 = q + h * v3
        v4 = qd + h * k3v
        t4 = ta + h * r3
        r4 = tr + h * k3r
        k4v = (t4 + tau_dist - mgl * sin(q4) - b * v4) / J
        k4r = wn2 * (u_d - t4) - c * r4
        q = q + h6 * (qd + 2.0 * v2 + 2.0 * v3 + v4)
        qd = qd + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        ta = ta + h6 * (tr + 2.0 * r2 + 2.0 * r3 + r4)
        tr = tr + h6 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r)
    return q, qd, ta, tr


def _rk4_ideal(constants: tuple, x: State, u_d: float, tau_dist: float, h: float, n: int) -> State:
    """n rk4_step's of h [s] with the ideal actuator (sea_wn = 0): q and qd as rk4_step computes them; the
    actuator's states, which do not feed back there, become (u_d, 0) as integrate() sets them."""
    _, _, J, mgl, b = constants
    sin = math.sin
    q, qd = x[0], x[1]
    lead = 0.0 + (u_d + tau_dist)  # rk4_step's first operation, ((0.0 + drive) - ...) - ..., the same each stage
    h2 = 0.5 * h
    h6 = h / 6.0
    for _ in range(n):
        k1v = (lead - mgl * sin(q) - b * qd) / J
        q2, v2 = q + h2 * qd, qd + h2 * k1v
        k2v = (lead - mgl * sin(q2) - b * v2) / J
        q3, v3 = q + h2 * v2, qd + h2 * k2v
        k3v = (lead - mgl * sin(q3) - b * v3) / J
        q4, v4 = q + h * v3, qd + h * k3v
        k4v = (lead - mgl * sin(q4) - b * v4) / J
        q, qd = q + h6 * (qd + 2.0 * v2 + 2.0 * v3 + v4), qd + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return q, qd, u_d, 0.0


class DelayLine:
    """u_d(t) = tau_cmd(t - delay) for a command held piecewise constant: (switch time [s], value [N.m]) pairs."""

    def __init__(self, delay: float, value_before_start: float = 0.0):
        self.delay = delay
        self.entries = deque([(-math.inf, value_before_start)])

    def push(self, t: float, value: float) -> None:
        """The command becomes `value` at t [s], so u_d becomes `value` at t + delay. No entry when `value` is the
        last entry's: u_d does not switch, and the integration is not split there (as the model-exchange twin, which
        makes a time event of every entry)."""
        if value != self.entries[-1][1]:
            self.entries.append((t + self.delay, value))

    def pieces(self, t0: float, t1: float) -> list[tuple[float, float]]:
        """(duration [s], u_d [N.m]) pieces covering [t0, t1]; switches within 1e-9*(t1 - t0) of an end snap to it."""
        eps = 1e-9 * (t1 - t0)
        entries = self.entries
        while len(entries) > 1 and entries[1][0] <= t0 + eps:
            entries.popleft()  # the value of entries[1] is already in effect at t0
        if len(entries) == 1 or entries[1][0] >= t1 - eps:
            return [(t1 - t0, entries[0][1])]  # no switch inside the step (the common case)
        pieces, start, value = [], t0, entries[0][1]
        for switch, next_value in list(entries)[1:]:
            if switch >= t1 - eps:
                break
            pieces.append((switch - start, value))
            start, value = switch, next_value
        pieces.append((t1 - start, value))
        return pieces

    def to_list(self) -> list:
        return [list(e) for e in self.entries]

    @classmethod
    def from_list(cls, delay: float, entries: list) -> "DelayLine":
        line = cls(delay)
        line.entries = deque((float(t), float(v)) for t, v in entries)
        return line


class Encoder:
    """q_meas = enc_res*floor(q/enc_res + 1/2) + N(0, noise_std^2) [rad], noise from a seeded generator.

    qd_meas is the backward difference of q_meas over the communication step [rad/s]; an ideal encoder
    (enc_res = 0 and noise_std = 0) reports q and qd themselves.
    """

    def __init__(self, seed: int):
        self.rng = random.Random(seed)

    def angle(self, q: float, enc_res: float, noise_std: float) -> float:
        if enc_res > 0.0:
            q = enc_res * math.floor(q / enc_res + 0.5)
        if noise_std > 0.0:
            q += self.rng.gauss(0.0, noise_std)
        return q

    def get_state(self) -> list:
        version, internal, gauss_next = self.rng.getstate()
        return [version, list(internal), gauss_next]

    def set_state(self, state: list) -> None:
        self.rng.setstate((state[0], tuple(state[1]), state[2]))
