"""Frequency-domain measurements: the single-period phasor transform (describing function) and the H1 FRF."""
from __future__ import annotations

import numpy as np


def first_harmonic(t: np.ndarray, y: np.ndarray, omega: float) -> complex:
    """Eq. (15): (omega / pi) * integral of y(t) e^(-j omega t) dt over the samples, which must span a whole number
    of periods 2 pi / omega on a uniform grid (rectangle rule on [t0, t0 + n T)). Returns the complex amplitude
    Y of y = Re(Y e^(j omega t)) + other harmonics."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    dt = t[1] - t[0]
    span = len(t) * dt
    periods = span * omega / (2.0 * np.pi)
    if abs(periods - round(periods)) > 1e-6 * max(1.0, periods) or round(periods) < 1:
        raise ValueError(f"the samples span {periods:.6g} periods of omega = {omega} rad/s; it must be a whole number")
    return complex(np.sum(y * np.exp(-1j * omega * t)) * dt * omega / (np.pi * round(periods)))


def describing_function(t: np.ndarray, q: np.ndarray, tau: np.ndarray, omega: float) -> complex:
    """tau's first harmonic over q's (q a sinusoid of frequency omega [rad/s]): N.m/rad for a stiffness."""
    return first_harmonic(t, tau, omega) / first_harmonic(t, q, omega)


def complex_stiffness_impedance(omega, k: float, beta: float, inertia: float):
    """Eq. (24) at s = j omega: Z = -m omega^2 + k (1 + 2j beta / pi) [N.m/rad]."""
    omega = np.asarray(omega, float)
    return -inertia * omega ** 2 + k * (1.0 + 2j * beta / np.pi)


def h1_frf(u: np.ndarray, y: np.ndarray, fs: float, nperseg: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H1 estimate of y/u, H = S_uy / S_uu, and the coherence |S_uy|^2 / (S_uu S_yy), by Welch averaging with a
    Hann window and 50 % overlap. Returns (omega [rad/s], H, coherence)."""
    from scipy import signal  # imported here: scipy.signal costs ~1 s, and only F.1 needs it

    f, s_uy = signal.csd(u, y, fs=fs, nperseg=nperseg)
    _, s_uu = signal.welch(u, fs=fs, nperseg=nperseg)
    _, s_yy = signal.welch(y, fs=fs, nperseg=nperseg)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = s_uy / s_uu
        coherence = np.abs(s_uy) ** 2 / (s_uu * s_yy)
    return 2.0 * np.pi * f, h, coherence
