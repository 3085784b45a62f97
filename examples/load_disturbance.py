"""LoadDisturbance: an external torque on the arm, bias + amplitude*sin(omega*(t - t_on)) from t_on on, 0 before.

A third FMU for the example system `disturbed_loop.yaml` (controller + plant + this), built by
`python examples/build_disturbance.py`. After a doStep(t, h) the output holds the torque at t + h; after
initialization it holds the torque at the start time.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class LoadDisturbance(Fmi2Slave):
    author = "phd-cosim examples"
    description = "External load torque: bias + amplitude*sin(omega*(t - t_on)) from t_on on"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.amplitude, self.omega, self.bias, self.t_on = 0.5, 6.283185307179586, 0.0, 0.5
        self.tau = 0.0
        for name, description in (("amplitude", "Amplitude [N.m]"), ("omega", "Angular frequency [rad/s]"),
                                  ("bias", "Constant part from t_on on [N.m]"), ("t_on", "Switch-on time [s]")):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable, description=description))
        self.register_variable(Real("tau", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    description="Disturbance torque [N.m]"))

    def _torque(self, t: float) -> float:
        if t < self.t_on:
            return 0.0
        return self.bias + self.amplitude * math.sin(self.omega * (t - self.t_on))

    def exit_initialization_mode(self):
        self.tau = self._torque(self.time if hasattr(self, "time") else 0.0)

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.time = start_time

    def do_step(self, current_time, step_size):
        self.tau = self._torque(current_time + step_size)
        return True
