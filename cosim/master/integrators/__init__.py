"""Solvers that integrate a model-exchange component's continuous states between two stop times (communication
points and event times) for the model-exchange adapter (cosim.master.fmi): 'cvode' (SUNDIALS CVODE as FMPy
ships it: BDF, Newton, dense linear solver, its rootfinding for state events), 'dopri5' (Dormand-Prince 5(4)
with error control: a one-step method, which loses nothing when the inputs jump at every communication point,
where CVode restarts), 'rk4' (classical fixed-step RK4, bit-reproducible, contract 1 of the model-exchange pieces)
and 'euler' (forward Euler with RK4's substep rule).

Every solver works on an OdeModel (the model-exchange adapter, FmuModel): nx states, nz event indicators, states()
and indicators_now() (copies of the current values), derivatives(t, x) and indicators(t, x) (set the FMU's time
and states, read back a new array), set_continuous(t, x), nominals(), completed_step() (the FMU told that an
integrator step completed: True when it asks for event mode) and, for CVode's callbacks, the pointer forms
derivatives_into(t, x_pointer, dx_pointer) and indicators_into(t, x_pointer, z_pointer).
`advance(t, t_stop)` integrates from t toward t_stop and returns (t_reached, state_event): it stops early at a
located state event (an event indicator changed sign) or a step event (completed_step asked for event mode).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.master.integrators.failure import SolverFailure

SOLVERS = ("cvode", "dopri5", "rk4", "euler")



@dataclass(frozen=True)
class SolverOptions:
    """solver: one of SOLVERS; rtol: CVode's and dopri5's relative tolerance (None: the FMU's default
    experiment's tolerance, else 1e-5, as fmpy); atol: their absolute tolerance [state units] (None: rtol * each
    state's nominal, as fmpy); max_step: their largest internal step [s] (None: unbounded within a macro step);
    rk4_step: the largest substep of 'rk4' and 'euler' [s] (None: the macro step, one substep per macro step)."""

    solver: str = "cvode"
    rtol: float | None = None
    atol: float | None = None
    max_step: float | None = None
    rk4_step: float | None = None

    def problems(self) -> str:
        """'' when the options are usable, else one line naming the option, its value and what is allowed."""
        if self.solver not in SOLVERS:
            return f"solver = {self.solver!r} is not known; choose one of {', '.join(SOLVERS)}"
        for name, upper in (("rtol", 1.0), ("atol", math.inf), ("max_step", math.inf), ("rk4_step", math.inf)):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0.0 < value < upper):
                allowed = "a number > 0 and < 1" if upper == 1.0 else "a finite number > 0"
                return f"{name} = {value!r} is not allowed; it must be {allowed}"
        return ""


def make_integrator(model, options: SolverOptions, rtol_default: float):
    """The integrator `options.solver` names, over `model` (an OdeModel); rtol_default when options.rtol is None."""
    if options.solver == "cvode":
        from cosim.master.integrators.cvode import CVodeIntegrator

        return CVodeIntegrator(model, options.rtol or rtol_default, options.atol, options.max_step)
    if options.solver == "dopri5":
        from cosim.master.integrators.dopri5 import Dopri5Integrator

        return Dopri5Integrator(model, options.rtol or rtol_default, options.atol, options.max_step)
    from cosim.master.integrators.fixed_step import FixedStepIntegrator

    return FixedStepIntegrator(model, options.rk4_step, options.solver)


__all__ = ["SOLVERS", "SolverFailure", "SolverOptions", "make_integrator"]
