"""Gain: y = k*u with direct feedthrough (pythonfmu declares outputs as depending on every input), for tests of
the master's ordering and algebraic-loop detection."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Gain(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.k = 0.0, 2.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    getter=lambda: self.k * self.u))

    def do_step(self, current_time, step_size):
        return True
