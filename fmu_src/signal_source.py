"""SignalSource: one signal of cosim.master.signals (constant, step, ramp, sine, chirp) as an FMI 2.0 co-simulation slave,
so that an experiment's signals travel with an SSP into any FMI host. The signal kind and its fields are
parameters; the output `y` is the signal.

Time semantics, those of the master's own signals: y = f(t0) in Initialization Mode already (from the
parameters set so far and the start time of fmi2SetupExperiment), so that a host that propagates the initial
values there (the inputs an FMU reads on leaving it, e.g. a clocked input held for the first tick) sees the
signal's value at t0, as it sees the master's own signals; after the n-th doStep
y = f(t0 + n*h), with t0 the time of the first doStep and h its step size, counted from the steps rather than from
the host's t (hosts accumulate time in floating point), so that every host sees the same values. Like the master's
grid, t0 + n*h is computed exactly from the decimals t0 and h were written as and rounded once (0.3, not
0.30000000000000004). A host that
transfers outputs before stepping (Jacobi) then feeds f(t_n) to the step from t_n, as the master does.

The equations are cosim/master/signals.py, bundled into the FMU as SignalSource_signals (standard library only).
"""
from dataclasses import dataclass
from fractions import Fraction
from math import lcm

from pythonfmu import DefaultExperiment, Fmi2Slave

from SignalSource_fmi2_plumbing import CheckedParameters, Declared, complete_model_description, fmi2_entry_points, \
    register_declared
from SignalSource_signals import Chirp, Constant, Ramp, Sine, Step

KINDS = {1: "constant", 2: "step", 3: "ramp", 4: "sine", 5: "chirp"}
SWEEPS = {1: "linear", 2: "exponential"}


@dataclass(frozen=True)
class SignalParams:
    kind: int = 1
    value: float = 0.0
    time: float = 0.0
    before: float = 0.0
    after: float = 1.0
    slope: float = 0.0
    start_time: float = 0.0
    offset: float = 0.0
    duration: float = 0.0
    amplitude: float = 0.0
    omega: float = 0.0
    phase: float = 0.0
    omega0: float = 0.0
    omega1: float = 0.0
    sweep: int = 1

    def check(self) -> "SignalParams":
        if self.kind not in KINDS:
            raise ValueError(f"kind = {self.kind!r} is not allowed; it must be one of {KINDS}")
        if self.sweep not in SWEEPS:
            raise ValueError(f"sweep = {self.sweep!r} is not allowed; it must be one of {SWEEPS}")
        for name, value in self.__dict__.items():
            if value != value or value in (float("inf"), float("-inf")):
                raise ValueError(f"{name} = {value!r} is not allowed; parameters must be finite")
        self.signal()
        return self

    def signal(self):
        """The cosim.master.signals object these parameters describe (ValueError when they describe none)."""
        kind = KINDS[self.kind]
        if kind == "constant":
            return Constant(self.value)
        if kind == "step":
            return Step(self.time, self.after, self.before)
        if kind == "ramp":
            return Ramp(self.slope, self.start_time, self.offset, self.duration if self.duration > 0 else
                        float("inf"))
        if kind == "sine":
            return Sine(self.amplitude, self.omega, self.phase, self.offset, self.start_time)
        return Chirp(self.amplitude, self.omega0, self.omega1, self.duration, self.start_time, SWEEPS[self.sweep])


def grid_time(t0: float, h: float, n: int) -> float:
    """t0 + n*h [s], exact in the decimals t0 and h were written as (their shortest repr), rounded once."""
    s, step = Fraction(repr(t0)), Fraction(repr(h))
    denominator = lcm(s.denominator, step.denominator)
    return (s.numerator * (denominator // s.denominator) + n * step.numerator * (denominator // step.denominator)) \
        / denominator


VARIABLES = (
    Declared("y", "output", "The signal f(t)"),
    Declared("kind", "parameter", "1 constant, 2 step, 3 ramp, 4 sine, 5 chirp", kind="Integer", min=1, max=5,
             fixed=True),
    Declared("value", "parameter", "constant: the value", fixed=True),
    Declared("time", "parameter", "step: switching time", "s", fixed=True),
    Declared("before", "parameter", "step: value before `time`", fixed=True),
    Declared("after", "parameter", "step: value from `time` on", fixed=True),
    Declared("slope", "parameter", "ramp: slope [unit of y per s]", fixed=True),
    Declared("start_time", "parameter", "ramp, sine, chirp: start", "s", fixed=True),
    Declared("offset", "parameter", "ramp, sine: offset", fixed=True),
    Declared("duration", "parameter", "ramp: rise time (0 = forever); chirp: sweep time (> 0)", "s", min=0.0,
             fixed=True),
    Declared("amplitude", "parameter", "sine, chirp: amplitude", fixed=True),
    Declared("omega", "parameter", "sine: angular frequency", "rad/s", fixed=True),
    Declared("phase", "parameter", "sine: phase", "rad", fixed=True),
    Declared("omega0", "parameter", "chirp: start angular frequency", "rad/s", fixed=True),
    Declared("omega1", "parameter", "chirp: end angular frequency", "rad/s", fixed=True),
    Declared("sweep", "parameter", "chirp: 1 linear, 2 exponential", kind="Integer", min=1, max=2, fixed=True),
)


@fmi2_entry_points
class SignalSource(Fmi2Slave):
    author = "phd-cosim developers"
    description = "A signal of time (constant, step, ramp, sine, linear or exponential chirp) on output y"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self._params = CheckedParameters(self, SignalParams())
        self._signal = None
        self._t0 = 0.0
        self._h = None
        self._steps = 0
        register_declared(self, VARIABLES, self._params.mark_changed)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time)

    @property
    def y(self) -> float:
        """The signal: f(t0) from the current parameters until initialization is left, then the value stepped to."""
        if self._signal is None:
            return float(self._params.current().signal()(self._t0))
        return self._y

    @y.setter
    def y(self, value: float) -> None:
        self._y = value

    def exit_initialization_mode(self):
        self._signal = self._params.current().signal()
        self.y = float(self._signal(self._t0))

    def do_step(self, current_time, step_size):
        if self._h is None:
            self._t0, self._h = float(current_time), float(step_size)
        self._steps += 1
        self.y = float(self._signal(grid_time(self._t0, self._h, self._steps)))
        return True

    def _get_fmu_state(self):
        state = {name: getattr(self, name) for name in ("y",) + self._params.names}
        state.update(_t0=self._t0, _h=self._h, _steps=self._steps)
        return state

    def _set_fmu_state(self, state):
        for name, value in state.items():
            setattr(self, name, value)
        self._params.mark_changed()
        self._signal = self._params.current().signal()

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        root = complete_model_description(root, VARIABLES, output_dependencies={"y": ()},
                                          initial_dependencies={"y": tuple(r.name for r in VARIABLES[1:])})
        for variable in root.find("ModelVariables"):  # y takes the unit of whatever input it drives: none here
            if variable.get("name") in ("y", "value", "before", "after", "slope", "offset", "amplitude"):
                del variable.find("Real").attrib["unit"]
        return root
