"""The FMI 3.0 model-exchange adapter of cosim.master.fmu_interface: the master integrates the component's
continuous states itself (cosim.master.fmi.me_integration, shared with FMI 2.0's fmi2_me: the solvers cvode,
dopri5, rk4 and euler, time events at nextEventTime, state events where an event indicator changes sign, step
events, the event iteration), over fmpy's FMU3Model and FMI 3.0's functions:
- instantiation: fmi3InstantiateModelExchange; initialization: fmi3EnterInitializationMode (start time), the start
  values and coupled initial values, fmi3ExitInitializationMode (FMI 3.0 model exchange leaves it in Event Mode),
  the event iteration, fmi3EnterContinuousTimeMode, the states from the FMU;
- solver calls: fmi3SetTime, fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives, fmi3GetEventIndicators,
  fmi3GetNominalsOfContinuousStates, fmi3CompletedIntegratorStep (when needsCompletedIntegratorStep);
- events: fmi3EnterEventMode, fmi3UpdateDiscreteStates until discreteStatesNeedUpdate is false (at most
  MAX_EVENT_ITERATIONS passes), its nextEventTime the next time event, terminateSimulation the run's end (as for
  co-simulation: the rows so far are the result), fmi3EnterContinuousTimeMode;
- inputs: continuous Float64 inputs set in Continuous-Time Mode (the solver restarts where a value changed); discrete
  inputs (any type, and Float64 of variability discrete) in Event Mode: a set in Continuous-Time Mode is an event.
Statuses as in fmi3_cs: Discard raises DiscardError (a discarded step), Error and Fatal SimulationError naming the
component, the function and the time (after Fatal nothing is called, not even fmi3FreeInstance). FMUs with clocks are
refused before this adapter (files.unsupported_kind). Instances are not pooled; the compiled loop runs none (it falls
back to the Python loop, as for FMI 2.0 model exchange).
"""
from __future__ import annotations

import ctypes

import numpy as np
from fmpy.fmi3 import FMU3Model

from cosim.master.fmi.fmi3_cs import Float64Access, FmuSlave3
from cosim.master.fmi.me_integration import (MAX_EVENT_ITERATIONS, STATE_FUNCTION, TIME_EVENT_SNAP,
                                             EventModeDiscretes, IntegratedModel, WatchesChanges, set_in_event_mode)
from cosim.master.fmu_interface import Discretes, Reals
from cosim.master.integrators import SolverOptions


class FmuModel3(IntegratedModel, FmuSlave3):
    """Instantiates the FMI 3.0 model-exchange interface of `fmu_path` as `name`, integrated with `solver`
    (cosim.master.integrators.SolverOptions; None: CVode with fmpy's defaults)."""

    INSTANTIATE = "fmi3InstantiateModelExchange"
    RAW = {"set_time": ("fmi3SetTime", [ctypes.c_void_p, ctypes.c_double]),
           "set_x": ("fmi3SetContinuousStates", STATE_FUNCTION),
           "get_x": ("fmi3GetContinuousStates", STATE_FUNCTION),
           "get_dx": ("fmi3GetContinuousStateDerivatives", STATE_FUNCTION),
           "get_z": ("fmi3GetEventIndicators", STATE_FUNCTION),
           "nominals": ("fmi3GetNominalsOfContinuousStates", STATE_FUNCTION),
           "completed": ("fmi3CompletedIntegratorStep", [ctypes.c_void_p, ctypes.c_bool,
                                                         ctypes.POINTER(ctypes.c_bool), ctypes.POINTER(ctypes.c_bool)])}
    CALLS = {"exit_initialization": ("fmi3ExitInitializationMode", "exitInitializationMode"),
             "enter_event": ("fmi3EnterEventMode", "enterEventMode"),
             "update": ("fmi3UpdateDiscreteStates", "updateDiscreteStates"),
             "enter_continuous": ("fmi3EnterContinuousTimeMode", "enterContinuousTimeMode"),
             "get_state": ("fmi3GetFMUState", "getFMUState"), "set_state": ("fmi3SetFMUState", "setFMUState"),
             "free_state": ("fmi3FreeFMUState", "freeFMUState")}
    BOOLEAN = ctypes.c_bool  # fmi3Boolean

    def __init__(self, name: str, fmu_path, solver: SolverOptions | None = None):
        options = self._checked_options(name, solver)
        super().__init__(name, fmu_path, reuse=False)
        self._setup_integration(options)

    # --- the hooks of FmuSlave3
    def _load(self, identifier: str, name: str):
        return FMU3Model(guid=self.md.guid, unzipDirectory=self.unzipped, modelIdentifier=identifier,
                         instanceName=name)

    def _instantiate_options(self) -> dict:
        """fmi3InstantiateModelExchange has no eventModeUsed or earlyReturnAllowed."""
        return {}

    def _bind_stepping(self, dll) -> None:
        self._bind_raw(dll)

    # --- values
    def reals_in(self, names) -> Reals:
        """Writer of Float64 inputs: tells the solver where a value changed; discrete ones are set in Event Mode."""
        checked = super().reals_in(names)  # Float64 inputs (else one line naming the variable and its type)
        discrete = any(self.variable(n).variability != "continuous" for n in names)
        kind = EventModeFloat64Access if discrete else ChangeWatchingFloat64Access
        return kind(self, checked.value_references, names)

    def discretes_in(self, names) -> Discretes:
        """Writer of discrete inputs (integers, Boolean, Float32, String, Binary): set in Event Mode."""
        return EventModeDiscretes(self, super().discretes_in(names))

    # --- state as bytes
    def serialize_state(self, state) -> bytes:
        """A state of get_state as bytes: the adapter's time, nextEventTime, states and indicators (float64), then
        fmi3SerializeFMUState's bytes."""
        fmu_state, time, next_event, x, z = state
        head = np.concatenate(([time, next_event], x, z)).astype("<f8").tobytes()
        return head + self._call("fmi3SerializeFMUState", self.fmu.serializeFMUState, fmu_state)

    def deserialize_state(self, data: bytes):
        """A state (as get_state's) from serialize_state's bytes (free it with free_state)."""
        n = 2 + self.nx + self.nz
        head = np.frombuffer(bytes(data[: 8 * n]), dtype="<f8")
        fmu_state = self._call("fmi3DeserializeFMUState", self.fmu.deserializeFMUState, bytes(data[8 * n:]))
        return (fmu_state, float(head[0]), float(head[1]), head[2: 2 + self.nx].copy(),
                head[2 + self.nx:].copy())


class ChangeWatchingFloat64Access(WatchesChanges, Float64Access):
    """fmi3SetFloat64 of a model-exchange component's continuous inputs (WatchesChanges)."""


class EventModeFloat64Access(ChangeWatchingFloat64Access):
    """fmi3SetFloat64 of Float64 inputs among which some are discrete: sent in Event Mode (an event when the
    component is in Continuous-Time Mode)."""

    def set(self, values=None) -> None:
        set_in_event_mode(self.slave, lambda: super(EventModeFloat64Access, self).set(values))


__all__ = ["FmuModel3", "MAX_EVENT_ITERATIONS", "TIME_EVENT_SNAP"]
