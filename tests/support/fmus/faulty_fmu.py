"""Faulty: a test FMU that fails on purpose from a chosen step: y = u (the input held over the step) until step
`fail_at`, where `mode` decides 1 = from then on doStep returns Discard for steps longer than `max_step` [s],
2 = doStep raises (fmi2Fatal), 3 = y becomes NaN. `count` (Integer output) counts the steps taken.
Like the project's FMUs it uses the plumbing's survives_exceptions guard against pythonfmu's double release."""
import math

from Faulty_fmi2_plumbing import survives_exceptions
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


@survives_exceptions
class Faulty(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.y, self.count, self.fail_at, self.mode, self.max_step = 0.0, 0.0, 0, 3, 0, 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Integer("count", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
        self.register_variable(Integer("fail_at", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Integer("mode", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("max_step", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        if self.count >= self.fail_at and self.mode == 1 and step_size > self.max_step:
            return False
        if self.count == self.fail_at and self.mode == 2:
            raise RuntimeError(f"deliberate failure at step {self.count}")
        self.y = math.nan if self.count == self.fail_at and self.mode == 3 else self.u
        self.count += 1
        return True
