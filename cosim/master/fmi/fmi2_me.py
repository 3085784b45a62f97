"""The FMI 2.0 model-exchange adapter of cosim.master.fmu_interface: the master integrates the component's
continuous states itself (cosim.master.fmi.me_integration, shared with FMI 3.0's fmi3_me: solvers, time, state and
step events, the event iteration), over fmpy's FMU2Model and FMI 2.0's functions:
- step events: fmi2CompletedIntegratorStep (when the FMU needs it);
- event iteration: fmi2EnterEventMode, fmi2NewDiscreteStates until no new discrete states are needed (at most
  MAX_EVENT_ITERATIONS passes), fmi2EnterContinuousTimeMode.
Initialization as FMI 2.0 ME prescribes: setup, enter and exit initialization mode, the event iteration,
continuous-time mode, states from the FMU.

Failures as in fmi2_cs: SimulationError names the component, what failed and the time (a NaN or infinite
derivative or event indicator, an event iteration that does not converge, a solver that cannot take a step, an
FMI call returning Error or Fatal); Discard from a call raises DiscardError (CVode first retries a smaller step).
The instance is never pooled (fmi2Reset of an ME instance is not trusted): recycle() frees it, and a prepared run
instantiates it again. The compiled loop has no native calls to make for it (native_calls() is None): a system
with an ME component runs the Python loop, with the same result.
"""
from __future__ import annotations

import ctypes

from fmpy.fmi2 import FMU2Model

from cosim.errors import ConfigurationError
from cosim.master.fmi.fmi2_cs import DiscreteAccess, FmuSlave, RealAccess
from cosim.master.fmi.me_integration import (MAX_EVENT_ITERATIONS, STATE_FUNCTION, TIME_EVENT_SNAP, IntegratedModel,
                                             SetsInEventMode, WatchesChanges)
from cosim.master.integrators import SolverOptions


class FmuModel(IntegratedModel, FmuSlave):
    """Instantiates the model-exchange interface of `fmu_path` as `name`, integrated with `solver`
    (cosim.master.integrators.SolverOptions; None: CVode with fmpy's defaults)."""

    RAW = {"set_time": ("fmi2SetTime", [ctypes.c_void_p, ctypes.c_double]),
           "set_x": ("fmi2SetContinuousStates", STATE_FUNCTION),
           "get_x": ("fmi2GetContinuousStates", STATE_FUNCTION),
           "get_dx": ("fmi2GetDerivatives", STATE_FUNCTION),
           "get_z": ("fmi2GetEventIndicators", STATE_FUNCTION),
           "nominals": ("fmi2GetNominalsOfContinuousStates", STATE_FUNCTION),
           "completed": ("fmi2CompletedIntegratorStep", [ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_int),
                                                         ctypes.POINTER(ctypes.c_int)])}
    CALLS = {"exit_initialization": ("fmi2ExitInitializationMode", "exitInitializationMode"),
             "enter_event": ("fmi2EnterEventMode", "enterEventMode"),
             "update": ("fmi2NewDiscreteStates", "newDiscreteStates"),
             "enter_continuous": ("fmi2EnterContinuousTimeMode", "enterContinuousTimeMode"),
             "get_state": ("fmi2GetFMUstate", "getFMUstate"), "set_state": ("fmi2SetFMUstate", "setFMUstate"),
             "free_state": ("fmi2FreeFMUstate", "freeFMUstate")}
    BOOLEAN = ctypes.c_int

    def __init__(self, name: str, fmu_path, solver: SolverOptions | None = None):
        options = self._checked_options(name, solver)
        super().__init__(name, fmu_path, reuse=False)
        self._setup_integration(options)

    def _load(self, identifier: str, name: str):
        return FMU2Model(guid=self.md.guid, unzipDirectory=self.unzipped, modelIdentifier=identifier,
                         instanceName=name)

    def _bind_stepping(self, dll) -> None:
        self._bind_raw(dll)

    @property
    def can_save_state(self) -> bool:
        return bool(self.interface.canGetAndSetFMUstate)

    # --- values
    def reals_in(self, names) -> "ChangeWatchingRealAccess":
        """Writer of Real inputs that tells the solver when a value changed (its right-hand side jumps there)."""
        return ChangeWatchingRealAccess(self, [self.variable(n, "input").valueReference for n in names], names)

    def discretes_in(self, names) -> "EventModeDiscreteAccess":
        """Writer of Integer/Boolean inputs: FMI 2.0 ME sets them in event mode, so a set in continuous-time mode
        is an event (enter event mode, set, iterate, back)."""
        variables = [self.variable(n, "input") for n in names]
        kinds = {"Boolean" if v.type == "Boolean" else "Integer" for v in variables}
        if len(kinds) > 1:
            raise ConfigurationError(f"component {self.name!r}: {', '.join(names)} mix Boolean and Integer")
        return EventModeDiscreteAccess(self, [v.valueReference for v in variables],
                                       kinds.pop() if kinds else "Integer", True)


class ChangeWatchingRealAccess(WatchesChanges, RealAccess):
    """fmi2SetReal of a model-exchange component's Real inputs (WatchesChanges)."""


class EventModeDiscreteAccess(SetsInEventMode, DiscreteAccess):
    """fmi2SetInteger / fmi2SetBoolean of a model-exchange component's inputs, in event mode (SetsInEventMode)."""


__all__ = ["FmuModel", "MAX_EVENT_ITERATIONS", "TIME_EVENT_SNAP"]
