"""PHDController: the PHD / PD / hysteretic joint-impedance law as an FMI 2.0 co-simulation slave (pythonfmu).

Sampled-data semantics: tau is valid after initialization and, after every doStep(t, h), holds the law evaluated on
the inputs set before that step (zero-order hold); the velocity low-pass then advances by h. The equations are in
phd_law.py; this file only declares variables and calls it. Standard library + bundled pythonfmu only.
"""
from dataclasses import fields
from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave
from pythonfmu.enums import Fmi2Status

from PHDController_fmi2_plumbing import (CheckedParameters, Declared, complete_model_description, fmi2_entry_points,
                                          non_finite_input, register_declared)
from phd_law import ControllerParams, FilterStep, controller_torque

DEFAULTS = ControllerParams()
INPUTS = ("q_des", "qd_des", "q", "qd")
PARAMETERS = tuple(f.name for f in fields(DEFAULTS))

VARIABLES = (
    Declared("q_des", "input", "Desired joint angle", "rad"),
    Declared("qd_des", "input", "Desired joint velocity", "rad/s"),
    Declared("q", "input", "Measured joint angle", "rad"),
    Declared("qd", "input", "Measured joint velocity (low-passed inside when wc > 0)", "rad/s"),
    Declared("tau", "output", "Commanded joint torque: feedback law + mgl_ff*sin(q), clipped to +-tau_max", "N.m"),
    Declared("law", "parameter", "Control law: 1 = PHD eq. (20), 2 = PD eq. (23), 3 = ideal hysteretic eq. (3)",
             kind="Integer", min=1, max=3, fixed=True),
    Declared("k", "parameter", "Stiffness k_PHD (laws 1, 3) or k_PD (law 2)", "N.m/rad", min=0.0),
    Declared("beta", "parameter", "Hysteretic damping factor, 0 <= beta < 1 (laws 1, 3)", "1", min=0.0, max=1.0),
    Declared("delta", "parameter", "Velocity smoothing of eq. (20), > 0 for law 1", "rad/s", min=0.0),
    Declared("nu", "parameter", "Minimum dissipation of eq. (20)", "N.m", min=0.0),
    Declared("b", "parameter", "PD damping (law 2)", "N.m.s/rad", min=0.0),
    Declared("wc", "parameter", "Cut-off of the 2nd-order velocity low-pass (zeta = 1/sqrt(2)); 0 = off", "rad/s",
             min=0.0, fixed=True),
    Declared("tau_max", "parameter", "Symmetric torque limit; 0 = none", "N.m", min=0.0),
    Declared("mgl_ff", "parameter", "Gravity feed-forward gain, tau_FF = mgl_ff*sin(q)", "N.m"),
)


@fmi2_entry_points
class PHDController(Fmi2Slave):
    author = "phd-cosim developers"
    description = ("Proportional-and-hysteretic-damping impedance controller (Brissonneau et al.), "
                   "with PD and ideal hysteretic laws, velocity low-pass, feed-forward and saturation")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.q_des = self.qd_des = self.q = self.qd = 0.0
        self.tau = 0.0
        self._params = CheckedParameters(self, DEFAULTS)
        self._qd_filtered = 0.0   # low-pass output y [rad/s]
        self._qdd_filtered = 0.0  # its derivative y' [rad/s2]
        self._filter = None       # FilterStep for (wc, h) below
        self._filter_wc = self._filter_h = 0.0
        register_declared(self, VARIABLES, self._params.mark_changed)

    def exit_initialization_mode(self):
        params = self._params.current()
        bad = non_finite_input(self, INPUTS)
        if bad:
            message = f"{self.instance_name}: {bad} at initialization"
            self.log(message, Fmi2Status.error)
            raise ValueError(message)
        self._qd_filtered, self._qdd_filtered = self.qd, 0.0  # filter starts at rest on the measured velocity
        self.tau = self._law_output(params)

    def do_step(self, current_time, step_size):
        params = self._params.current()
        q_des, qd_des, q, qd = self.q_des, self.qd_des, self.q, self.qd
        if not (isfinite(q_des) and isfinite(qd_des) and isfinite(q) and isfinite(qd)):
            bad = non_finite_input(self, INPUTS)
            self.log(f"{self.instance_name}: {bad}; step at t = {current_time!r} s refused", Fmi2Status.discard)
            return False
        wc = params.wc
        if wc > 0.0:
            self.tau = controller_torque(params, q_des, qd_des, q, self._qd_filtered)
            # the low-pass coefficients are recomputed when wc or h changed by more than 1e-9 relative: hosts that
            # take h as a difference of float times (libcosim) jitter it by a few ulps, which must not change it
            if wc != self._filter_wc or abs(step_size - self._filter_h) > 1e-9 * step_size:
                self._filter, self._filter_wc, self._filter_h = FilterStep.exact(wc, step_size), wc, step_size
            self._qd_filtered, self._qdd_filtered = self._filter.advance(self._qd_filtered, self._qdd_filtered, qd)
        else:
            self.tau = controller_torque(params, q_des, qd_des, q, qd)
        return True

    def _law_output(self, params: ControllerParams) -> float:
        qd = self._qd_filtered if params.wc > 0.0 else self.qd
        return controller_torque(params, self.q_des, self.qd_des, self.q, qd)

    # Whole state, low-pass included, for fmi2GetFMUstate / fmi2SetFMUstate (JSON-serialisable).
    def _get_fmu_state(self):
        state = {name: getattr(self, name) for name in INPUTS + PARAMETERS + ("tau",)}
        for name in ("_qd_filtered", "_qdd_filtered", "_filter_wc", "_filter_h"):
            state[name] = getattr(self, name)
        return state

    def _set_fmu_state(self, state):
        for name, value in state.items():
            setattr(self, name, value)
        self._params.mark_changed()
        if self._filter_wc > 0.0:
            self._filter = FilterStep.exact(self._filter_wc, self._filter_h)

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        return complete_model_description(
            root, VARIABLES, output_dependencies={"tau": ()},
            initial_dependencies={"tau": INPUTS + PARAMETERS})
