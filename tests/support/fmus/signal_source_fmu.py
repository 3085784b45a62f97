"""SignalSource: a test FMU whose outputs are fixed functions of time, to drive PHDController in any host.

After initialization the outputs hold the signals at t = 0; after the n-th doStep they hold them at n*h, with h
the first step size, counted from the steps rather than from the host's t and h (hosts accumulate time or take h as
a difference of times in floating point), so that every host feeds the controller bit-identical inputs. A host
that transfers outputs before stepping (Jacobi) then feeds the controller the signals sampled at each grid point.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

SIGNALS = ("q_des", "qd_des", "q", "qd")


def signals(t: float) -> tuple:
    """(q_des [rad], qd_des [rad/s], q [rad], qd [rad/s]) at t [s]: both error signs and zero crossings occur."""
    return (0.3 + 0.5 * math.sin(2.0 * t), 1.0 * math.cos(2.0 * t),
            0.4 * math.sin(3.0 * t + 0.3), 1.2 * math.cos(3.0 * t + 0.3) + 0.3 * math.sin(37.0 * t))


class SignalSource(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._steps = 0
        self._h = None
        self._set(0.0)
        for name in SIGNALS:
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous))

    def _set(self, t):
        for name, value in zip(SIGNALS, signals(t)):
            setattr(self, name, value)

    def do_step(self, current_time, step_size):
        self._steps += 1
        self._h = self._h or step_size
        self._set(self._steps * self._h)
        return True
