"""ArmPlant: 1-DOF arm, series-elastic-actuator torque lag with delay, and encoder, as an FMI 2.0 CS slave.

Inputs are held over each communication step. After initialization and after every doStep the outputs are the
values at the communication point: the states q, qd, the actuator torque tau_act (for the ideal actuator: the
delayed command applied just before that point) and the encoder readings. No output depends directly on an input.
The equations are in arm_dynamics.py; this file only declares variables and calls it.
"""
from dataclasses import fields
from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave
from pythonfmu.enums import Fmi2Status

from arm_dynamics import DelayLine, Encoder, PlantParams, integrate
from ArmPlant_fmi2_plumbing import (CheckedParameters, Declared, complete_model_description, fmi2_entry_points,
                                     non_finite_input, register_declared)

DEFAULTS = PlantParams()
INPUTS = ("tau_cmd", "tau_dist")
OUTPUTS = ("q", "qd", "q_meas", "qd_meas", "tau_act")
PARAMETERS = tuple(f.name for f in fields(DEFAULTS))

VARIABLES = (
    Declared("tau_cmd", "input", "Torque command to the actuator", "N.m"),
    Declared("tau_dist", "input", "External disturbance torque on the arm", "N.m"),
    Declared("q", "output", "Joint angle (0 = hanging down)", "rad"),
    Declared("qd", "output", "Joint velocity", "rad/s"),
    Declared("q_meas", "output", "Encoder angle: q quantized to enc_res plus Gaussian noise", "rad"),
    Declared("qd_meas", "output", "Drive velocity: backward difference of q_meas over the step", "rad/s"),
    Declared("tau_act", "output", "Torque the actuator applies to the arm", "N.m"),
    Declared("J", "parameter", "Arm inertia about the joint", "kg.m2", min=0.0),
    Declared("mgl", "parameter", "Gravity torque amplitude, tau_g = -mgl*sin(q)", "N.m"),
    Declared("b_visc", "parameter", "Viscous joint friction", "N.m.s/rad", min=0.0),
    Declared("sea_wn", "parameter", "Natural frequency of the actuator torque loop; 0 = ideal actuator", "rad/s",
             min=0.0, fixed=True),
    Declared("sea_zeta", "parameter", "Damping ratio of the actuator torque loop", "1", min=0.0, fixed=True),
    Declared("sea_delay", "parameter", "Transport delay of the torque command", "s", min=0.0, fixed=True),
    Declared("q0", "parameter", "Initial joint angle", "rad", fixed=True),
    Declared("qd0", "parameter", "Initial joint velocity", "rad/s", fixed=True),
    Declared("enc_res", "parameter", "Encoder resolution; 0 = no quantization", "rad", min=0.0),
    Declared("noise_std", "parameter", "Standard deviation of the encoder noise; 0 = none", "rad", min=0.0),
    Declared("seed", "parameter", "Seed of the encoder noise generator", kind="Integer", fixed=True),
    Declared("sample_period", "parameter", "Encoder sample period in model exchange (ME only; co-simulation "
             "samples the encoder at every communication point and ignores it)", "s", fixed=True),
)


@fmi2_entry_points
class ArmPlant(Fmi2Slave):
    author = "phd-cosim developers"
    description = ("1-DOF arm with gravity and viscous friction, driven through a series-elastic actuator's "
                   "delayed 2nd-order torque loop, measured by a quantizing, noisy encoder")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau_cmd = self.tau_dist = 0.0
        self._params = CheckedParameters(self, DEFAULTS)
        self._x = (DEFAULTS.q0, DEFAULTS.qd0, 0.0, 0.0)
        self._delay = DelayLine(DEFAULTS.sea_delay)
        self._encoder = Encoder(DEFAULTS.seed)
        self._publish(DEFAULTS, True)
        register_declared(self, VARIABLES, self._params.mark_changed)

    def exit_initialization_mode(self):
        p = self._params.current()
        self._x = (p.q0, p.qd0, 0.0, 0.0)  # the actuator starts unloaded; commands before the start are 0
        self._delay = DelayLine(p.sea_delay)
        self._encoder = Encoder(p.seed)
        self._publish(p, True)

    def do_step(self, current_time, step_size):
        p = self._params.current()
        tau_cmd, tau_dist = self.tau_cmd, self.tau_dist
        if not (isfinite(tau_cmd) and isfinite(tau_dist)):
            bad = non_finite_input(self, INPUTS)
            self.log(f"{self.instance_name}: {bad}; step at t = {current_time!r} s refused", Fmi2Status.discard)
            return False
        if p.sea_delay == 0.0:  # no delay: the held command acts over the whole step [t, t + h]
            # its length as the delayed path and a model-exchange master measure it: (t + h) - t, not h
            self._x = integrate(p, self._x, tau_cmd, tau_dist, (current_time + step_size) - current_time)
        else:
            delay = self._delay
            delay.push(current_time, tau_cmd)
            x = self._x
            for duration, u_d in delay.pieces(current_time, current_time + step_size):
                x = integrate(p, x, u_d, tau_dist, duration)
            self._x = x
        self._publish(p, False, step_size)
        return True

    def _publish(self, p: PlantParams, first: bool, step_size: float = 0.0):
        """Copy the state to the outputs and take an encoder reading."""
        q, qd, tau_act, _ = self._x
        self.q, self.qd, self.tau_act = q, qd, tau_act
        if p.enc_res == 0.0 and p.noise_std == 0.0:
            self.q_meas, self.qd_meas = q, qd
            return
        previous = self.q_meas
        self.q_meas = q_meas = self._encoder.angle(q, p.enc_res, p.noise_std)
        self.qd_meas = p.qd0 if first else (q_meas - previous) / step_size

    # Whole state, delay line and noise generator included, for fmi2GetFMUstate / fmi2SetFMUstate (JSON-able).
    def _get_fmu_state(self):
        state = {name: getattr(self, name) for name in INPUTS + OUTPUTS + PARAMETERS}
        state["_x"], state["_delay"] = list(self._x), self._delay.to_list()
        state["_encoder"] = self._encoder.get_state()
        return state

    def _set_fmu_state(self, state):
        for name in INPUTS + OUTPUTS + PARAMETERS:
            setattr(self, name, state[name])
        self._params.mark_changed()
        self._x = tuple(state["_x"])
        self._delay = DelayLine.from_list(state["sea_delay"], state["_delay"])
        self._encoder.set_state(state["_encoder"])

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        encoder = ("enc_res", "noise_std", "seed")
        return complete_model_description(
            root, VARIABLES, output_dependencies={name: () for name in OUTPUTS},
            initial_dependencies={"q": ("q0",), "qd": ("qd0",), "q_meas": ("q0",) + encoder,
                                  "qd_meas": ("qd0",) + encoder, "tau_act": ()})
