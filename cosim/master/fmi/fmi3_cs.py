"""The FMI 3.0 co-simulation adapter of cosim.master.fmu_interface, for FMUs without clocks (with periodic input
clocks: its subclass in fmi3_clocks): one instance over
fmpy's FMU3Slave, instantiated with eventModeUsed = false and earlyReturnAllowed = false, its hot-path calls
(fmi3GetFloat64 / fmi3SetFloat64 / fmi3DoStep) straight into the binary with preallocated arrays.

fmi3DoStep's outcome: terminateSimulation (with OK, Warning or Discard) raises TerminateRequest at its
lastSuccessfulTime (the rows so far are the result, as an FMI 2.0 Discard with fmi2Terminated); Discard alone
raises DiscardError (a retry in smaller steps may follow); Error and Fatal raise SimulationError naming the
component, the function, the status and the time (after Fatal no call follows, not even fmi3FreeInstance);
eventHandlingNeeded cannot be set (Event Mode is not used) and earlyReturn cannot happen (not allowed): an FMU
that sets either breaks the standard and is stopped with a line saying so.

Types: Float64 as the loops' Real, Int32 as Integer, Boolean, Enumeration and String as named; start values of
every type (Float32, Int8 .. UInt64, Binary as bytes or hex text). Arrays are refused by name (connect, record and
set scalars). native_calls() gives the compiled loop FMI 3.0's functions (NativeCalls.abi = 3), so both loops
run FMI 3.0 components with the same results. Instances are not pooled or reset for a later run
(can_reset False): each run instantiates its own.
"""
from __future__ import annotations

import ctypes
import re
from collections import deque
from functools import partial

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3ValueReference

from cosim.errors import ConfigurationError, DiscardError, SimulationError, TerminateRequest
from cosim.master.dependencies import feedthrough
from cosim.master.fmi.files import open_fmu
from cosim.master.fmi.variable_types import loop_variables, scalar_value
from cosim.master.fmu_interface import Discretes, FmuInstance, NativeCalls, Reals, StepWatch
from cosim.platform import signal_guard
from cosim.platform.fmpy_logging import message_text
from cosim.platform.wording import article
from cosim.platform.working_directory import KeptDirectory

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal"]
_VR_P = ctypes.POINTER(fmi3ValueReference)
# FMI 3.0 type -> the ctypes element of its fmi3Get/Set array
CTYPES = {"Float32": ctypes.c_float, "Float64": ctypes.c_double, "Int8": ctypes.c_int8, "UInt8": ctypes.c_uint8,
          "Int16": ctypes.c_int16, "UInt16": ctypes.c_uint16, "Int32": ctypes.c_int32, "UInt32": ctypes.c_uint32,
          "Int64": ctypes.c_int64, "UInt64": ctypes.c_uint64, "Boolean": ctypes.c_bool,
          "Enumeration": ctypes.c_int64}
FUNCTION_TYPE = {"Enumeration": "Int64"}  # FMI 3.0 gets and sets Enumerations as Int64


class FmuSlave3(FmuInstance):
    """Instantiates the FMI 3.0 co-simulation FMU `fmu_path` as `name` (no clocks: files.unsupported_kind)."""

    KIND = "co-simulation"  # how messages name the interface (fmi3_me: model-exchange)
    INSTANTIATE = "fmi3InstantiateCoSimulation"

    def __init__(self, name: str, fmu_path, reuse: bool = True):
        """reuse is accepted for the interface's sake; FMI 3.0 instances are never pooled (can_reset False)."""
        self.name = name
        self.kept = KeptDirectory()
        self.md, self.unzipped = open_fmu(name, fmu_path)
        self.interface = self._interface_of(self.md)
        self.variables = {v.name: v for v in loop_variables(self.md)}
        self.log: deque = deque(maxlen=20)
        self.freed = self.initialized = self.broken = self.in_doubt = self.terminated = False
        self.failure = 0
        self.no_prior_state = 1
        self.watch = StepWatch()
        self.time = 0.0
        self.reuse = False
        self._instantiate(name)
        self.component = self.fmu.component
        dll = self.fmu.dll
        self.raw_get_float64, self.raw_set_float64 = dll.fmi3GetFloat64, dll.fmi3SetFloat64
        for f in (self.raw_get_float64, self.raw_set_float64):
            f.argtypes = [ctypes.c_void_p, _VR_P, ctypes.c_size_t, ctypes.POINTER(fmi3Float64), ctypes.c_size_t]
            f.restype = ctypes.c_int
        self._bind_stepping(dll)
        self.raw_get_int32 = dll.fmi3GetInt32
        self.raw_get_int32.argtypes = [ctypes.c_void_p, _VR_P, ctypes.c_size_t, ctypes.POINTER(ctypes.c_int32),
                                       ctypes.c_size_t]
        self.raw_get_int32.restype = ctypes.c_int

    @staticmethod
    def _interface_of(md):
        """The part of the model description this adapter runs (its modelIdentifier names the binary)."""
        return md.coSimulation

    def _bind_stepping(self, dll) -> None:
        """The interface's hot-path functions, straight from the binary (co-simulation: fmi3DoStep)."""
        self.outcome = StepOutcome()  # fmi3DoStep's outputs, here for both loops (NativeCalls.step_out)
        base = ctypes.addressof(self.outcome)
        self._flags = [ctypes.cast(base + getattr(StepOutcome, f).offset, ctypes.POINTER(kind)) for f, kind in
                       (("event", fmi3Boolean), ("terminate", fmi3Boolean), ("early", fmi3Boolean),
                        ("last", fmi3Float64))]
        step = dll.fmi3DoStep
        step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, fmi3Boolean,
                         ctypes.POINTER(fmi3Boolean), ctypes.POINTER(fmi3Boolean), ctypes.POINTER(fmi3Boolean),
                         ctypes.POINTER(fmi3Float64)]
        step.restype = ctypes.c_int
        self._step_function = step
        self._raw_do_step = partial(_call_do_step, step, self.component, *self._flags)

    def _instantiate(self, name: str) -> None:
        identifier = self.interface.modelIdentifier
        library = f"binaries/{fmpy.platform_tuple}/{identifier}{fmpy.sharedLibraryExtension}"
        try:
            self.fmu = self._load(identifier, name)
        except AttributeError as error:  # ctypes: "<library>: undefined symbol: fmi3DoStep"
            named = re.findall(r"fmi3\w+", str(error))
            missing = named[-1] if named else " ".join(str(error).split())
            raise ConfigurationError(f"component {name!r}: {library} lacks the FMI 3.0 function {missing}, which "
                                     f"every {self.KIND} FMU must export") from None
        except OSError as error:
            raise ConfigurationError(f"component {name!r}: {library} cannot be loaded: "
                                     f"{' '.join(str(error).split())}") from None
        finally:
            self._undo_host_changes(f"component {name!r}: loading its binary")
        log = self.log

        def route(_environment, status, _category, message):  # the text as written: never formatted
            try:
                log.append((status, message_text(message)))
            except BaseException:  # noqa: BLE001 - nothing may unwind through the FMU's C frames
                pass

        options = self._instantiate_options()
        try:
            self.fmu.instantiate(loggingOn=True, logMessage=route, **options)
        except Exception:  # noqa: BLE001 - fmpy raises a bare Exception when fmi3InstantiateCoSimulation is NULL
            said = "; ".join(" ".join(text.split()) for _, text in self.log)
            raise ConfigurationError(f"component {name!r}: {self.INSTANTIATE} failed"
                                     + (f": {said}" if said else "")) from None
        finally:
            self._undo_host_changes(f"component {name!r}: {self.INSTANTIATE}")

    def _load(self, identifier: str, name: str):
        """fmpy's object for the binary (co-simulation: FMU3Slave)."""
        return FMU3Slave(guid=self.md.guid, unzipDirectory=self.unzipped, modelIdentifier=identifier,
                         instanceName=name)

    def _instantiate_options(self) -> dict:
        """fmi3InstantiateCoSimulation's eventModeUsed and earlyReturnAllowed: false here (fmi3_clocks: Event Mode)."""
        return dict(eventModeUsed=False, earlyReturnAllowed=False)

    def _undo_host_changes(self, what: str) -> None:
        self.kept.restore(what)
        signal_guard.rearm()

    def variable(self, name: str, causality: str | None = None):
        """As FmuInstance.variable; an array (or an element 'x[1]' of one) is refused by name: the master
        connects, records and sets scalars only."""
        if name not in self.variables:
            base = name.split("[", 1)[0]
            if base in self.variables and self.variables[base].shape:
                raise ConfigurationError(f"{self.name}.{name}: {base} is an array (dimensions "
                                         f"{list(self.variables[base].shape)}); this master connects, records and "
                                         "sets FMI 3.0 scalars only, not arrays or their elements")
        v = super().variable(name, causality)
        if v.shape:
            raise ConfigurationError(f"{self.name}.{name} is an array (dimensions {list(v.shape)}); this master "
                                     "connects, records and sets FMI 3.0 scalars only")
        return v

    def direct_dependencies(self, initialization: bool) -> dict[str, set[str]]:
        return feedthrough(self.md, initialization)

    def describe_stepping(self, t: float) -> str:
        return f"component {self.name!r} was stepping (fmi3DoStep at t = {t!r} s)"

    def fail(self, what: str, status: int):
        """Raise SimulationError (DiscardError for Discard) for `what` having returned `status`, with the FMU's
        recent messages."""
        self.broken = self.broken or status >= 3
        self.failure = max(self.failure, status)
        said = "; ".join(" ".join(text.split()) for level, text in self.log if level >= 1)
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        error = DiscardError if status == 2 else SimulationError
        raise error(f"{self.name}: {what} returned {label} at t = {self.time!r} s" + (f": {said}" if said else ""))

    def _call(self, what: str, function, *args):
        self.log.clear()
        try:
            return function(*args)
        except FMICallException as error:
            self.fail(what, error.status)
        except BaseException:
            self.in_doubt = True
            raise
        finally:
            self._undo_host_changes(f"component {self.name!r}: {what}")

    # initialization
    def set_start_values(self, values: dict) -> None:
        """One fmi3Set<Type> call per value, in the given order (Binary: bytes, or hex text such as '0a ff')."""
        for name, value in values.items():
            v = self.variable(name)
            setter = getattr(self.fmu, "set" + FUNCTION_TYPE.get(v.storage, v.storage), None)
            if setter is None or v.storage == "Clock":
                raise ConfigurationError(f"{self.name}.{name} is {article(v.storage)}; it cannot be set")
            self._call(f"fmi3Set{FUNCTION_TYPE.get(v.storage, v.storage)}({name})", setter, [v.valueReference],
                       [scalar_value(f"{self.name}.{name}", v.storage, value, ConfigurationError)])

    def enter_initialization(self, start_time: float) -> None:
        self.time = start_time
        self._call("fmi3EnterInitializationMode", self.fmu.enterInitializationMode, None, start_time, None)

    def exit_initialization(self) -> None:
        self._call("fmi3ExitInitializationMode", self.fmu.exitInitializationMode)
        self.initialized = True

    # values
    def reals_out(self, names) -> Reals:
        return self._reals(names, None)

    def reals_in(self, names) -> Reals:
        return self._reals(names, "input")

    def _reals(self, names, causality) -> Reals:
        variables = [self.variable(n, causality) for n in names]
        for v in variables:
            if v.storage != "Float64":
                raise ConfigurationError(f"{self.name}.{v.name} is {article(v.storage)}, not a Float64")
        return Float64Access(self, [v.valueReference for v in variables], names)

    def discretes_out(self, names) -> Discretes:
        return self._discretes(names, None, write=False)

    def discretes_in(self, names) -> Discretes:
        return self._discretes(names, "input", write=True)

    def _discretes(self, names, causality, write: bool) -> Discretes:
        """One accessor per exact type among `names` (integers, Boolean, Float32), joined when there are several."""
        variables = [self.variable(n, causality) for n in names]
        if variables and variables[0].storage in ("String", "Binary"):
            if len({v.storage for v in variables}) > 1:
                raise ConfigurationError(f"component {self.name!r}: {', '.join(names)} mix types")
            return TextAccess(self, [v.valueReference for v in variables], variables[0].storage, write)
        for v in variables:
            if v.storage not in CTYPES or v.storage == "Float64":
                raise ConfigurationError(f"{self.name}.{v.name} is {article(v.storage)}, not an integer, Boolean or "
                                         "Float32")
        by_type: dict[str, list] = {}
        for position, v in enumerate(variables):
            by_type.setdefault(v.storage, []).append((position, v.valueReference))
        parts = [(positions, DiscreteAccess3(self, vrs, storage, write))
                 for storage, pairs in by_type.items() for positions, vrs in [tuple(zip(*pairs))]]
        if len(parts) == 1:
            return parts[0][1]
        return JoinedDiscretes(parts, len(variables))

    # stepping
    def do_step(self, t: float, h: float) -> None:
        self.time = t
        self.watch.instance = self
        status = self._raw_do_step(t, h, self.no_prior_state)
        outcome = self.outcome
        if status > 1 or outcome.terminate or outcome.event or outcome.early:
            self._step_failed(t, status)
        self.time = t + h

    def _step_failed(self, t: float, status: int) -> None:
        """Raise what fmi3DoStep from t [s] returning `status` with the flags in `outcome` means: terminateSimulation
        (with OK, Warning or Discard) TerminateRequest at lastSuccessfulTime; Discard, Error, Fatal as any call;
        eventHandlingNeeded or earlyReturn (never allowed here) SimulationError saying so."""
        outcome = self.outcome
        if status <= 2 and outcome.terminate:
            self.terminated = True
            said = "; ".join(" ".join(text.split()) for level, text in self.log if level >= 1)
            raise TerminateRequest(self.name, t, float(outcome.last), said, flag="terminateSimulation")
        if status > 1:
            self.fail("fmi3DoStep", status)
        self.broken = True
        what = "eventHandlingNeeded" if outcome.event else "earlyReturn"
        raise SimulationError(f"{self.name}: fmi3DoStep set {what} at t = {t!r} s, though the instance was "
                              "instantiated with eventModeUsed = false and earlyReturnAllowed = false (the FMU "
                              "breaks FMI 3.0)")

    def native_calls(self) -> NativeCalls:
        """fmi3GetFloat64, fmi3SetFloat64, fmi3DoStep (its outputs into `outcome`) and fmi3GetInt32, FMI 3.0's
        signatures (abi 3); no Boolean getter (FMI 3.0 Booleans are bytes, the compiled loop reads int32s)."""
        return NativeCalls(getattr(self.component, "value", self.component) or 0, _address(self.raw_get_float64),
                           _address(self.raw_set_float64), _address(self._step_function),
                           _address(self.raw_get_int32), 0, abi=3, step_out=ctypes.addressof(self.outcome))

    def native_failed(self, call: str, status: int) -> None:
        if call == "do_step":
            self._step_failed(self.time, status)
        self.fail({"get_real": "fmi3GetFloat64", "set_real": "fmi3SetFloat64",
                   "get_integer": "fmi3GetInt32"}.get(call, call), status)

    # capabilities
    @property
    def can_vary_step(self) -> bool:
        return bool(self.interface.canHandleVariableCommunicationStepSize)

    @property
    def can_save_state(self) -> bool:
        return bool(self.interface.canGetAndSetFMUstate)  # fmpy spells FMI 3.0's canGetAndSetFMUState so

    # state
    def get_state(self):
        return self._call("fmi3GetFMUState", self.fmu.getFMUState)

    def set_state(self, state) -> None:
        self._call("fmi3SetFMUState", self.fmu.setFMUState, state)

    def free_state(self, state) -> None:
        self._call("fmi3FreeFMUState", self.fmu.freeFMUState, state)

    def serialize_state(self, state) -> bytes:
        """The saved state as bytes (canSerializeFMUState)."""
        return self._call("fmi3SerializeFMUState", self.fmu.serializeFMUState, state)

    def deserialize_state(self, data: bytes):
        """A state from serialize_state's bytes (free it with free_state)."""
        return self._call("fmi3DeserializeFMUState", self.fmu.deserializeFMUState, data)

    # end
    def free(self) -> None:
        """fmi3Terminate (when initialized and nothing failed worse than Discard), then fmi3FreeInstance (not after
        Fatal: FMI 3.0 allows no further call); safe to call twice."""
        if self.freed:
            return
        self.freed = True
        try:
            if self.initialized and not self.broken:
                self.ending = "fmi3Terminate"
                try:
                    self.fmu.terminate()
                except FMICallException as error:
                    self.failure = max(self.failure, error.status)
            if self.failure < 4:
                self.ending = "fmi3FreeInstance"
                self.fmu.freeInstance()
        finally:
            self._undo_host_changes(f"component {self.name!r}: fmi3Terminate or fmi3FreeInstance")

    def recycle(self) -> bool:
        """FMI 3.0 instances are not reset for another run: freed, False (cosim.master.prepared_run)."""
        self.free()
        return False


class StepOutcome(ctypes.Structure):
    """fmi3DoStep's four outputs at fixed offsets (0, 1, 2: the flags; 8: lastSuccessfulTime [s])."""

    _fields_ = [("event", ctypes.c_bool), ("terminate", ctypes.c_bool), ("early", ctypes.c_bool),
                ("last", ctypes.c_double)]


assert [getattr(StepOutcome, f).offset for f in ("event", "terminate", "early", "last")] == [0, 1, 2, 8]


def _call_do_step(step, component, event, terminate, early, last, t, h, no_prior_state):
    return step(component, t, h, no_prior_state, event, terminate, early, last)


def _address(function) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value


class Float64Access(Reals):
    """fmi3GetFloat64 / fmi3SetFloat64 of a fixed list of scalar Float64 variables through preallocated arrays."""

    def __init__(self, slave: FmuSlave3, vrs: list, names):
        self.slave, self.names, self.n = slave, list(names), len(vrs)
        self.vrs = (fmi3ValueReference * self.n)(*vrs)
        self.value_references = list(vrs)
        self.values = (fmi3Float64 * max(1, self.n))()
        self._get = partial(slave.raw_get_float64, slave.component, self.vrs, self.n, self.values, self.n)
        self._set = partial(slave.raw_set_float64, slave.component, self.vrs, self.n, self.values, self.n)

    def get(self):
        if self.n:
            status = self._get()
            if status > 1:
                self.slave.fail("fmi3GetFloat64", status)
        return self.values

    def set(self, values=None) -> None:
        if self.n:
            if values is not None:
                self.values[: self.n] = values
            status = self._set()
            if status > 1:
                self.slave.fail("fmi3SetFloat64", status)


class DiscreteAccess3(Discretes):
    """fmi3Get/Set<Int8 .. UInt64, Boolean, Int64 for Enumerations, Float32> of a fixed list of scalars of one type;
    values as Python ints (Boolean 0 or 1; Float32 as floats). `kind` is 'Boolean', 'Integer' or 'Float32'."""

    def __init__(self, slave: FmuSlave3, vrs: list, storage: str, write: bool):
        function_type = FUNCTION_TYPE.get(storage, storage)
        self.what = f"fmi3{'Set' if write else 'Get'}{function_type}"
        element = CTYPES[storage if storage != "Enumeration" else "Enumeration"]
        function = getattr(slave.fmu.dll, self.what)
        function.argtypes = [ctypes.c_void_p, _VR_P, ctypes.c_size_t, ctypes.POINTER(element), ctypes.c_size_t]
        function.restype = ctypes.c_int
        self.slave, self.storage, self.n = slave, storage, len(vrs)
        self.kind = storage if storage in ("Boolean", "Float32") else "Integer"
        self.vrs = (fmi3ValueReference * self.n)(*vrs)
        self.value_references = list(vrs)
        self.values = (element * max(1, self.n))()
        self._call = partial(function, slave.component, self.vrs, self.n, self.values, self.n)

    def get(self) -> list[int]:
        status = self._call()
        if status > 1:
            self.slave.fail(self.what, status)
        values = self.values[: self.n]
        return values if self.storage == "Float32" else [int(v) for v in values]

    def set(self) -> None:
        status = self._call()
        if status > 1:
            self.slave.fail(self.what, status)


class JoinedDiscretes(Discretes):
    """Several DiscreteAccess3 of one component read or written as one list (`parts`: (positions, accessor))."""

    def __init__(self, parts, n: int):
        self.parts, self.n = parts, n
        self.kind, self.storage = parts[0][1].kind, "mixed"  # (no native getter reads a mix)
        self.values = [0] * max(1, n)
        self.value_references = [0] * n
        for positions, access in parts:
            for position, vr in zip(positions, access.value_references):
                self.value_references[position] = vr

    def get(self) -> list:
        for positions, access in self.parts:
            for position, value in zip(positions, access.get()):
                self.values[position] = value
        return self.values[: self.n]

    def set(self) -> None:
        for positions, access in self.parts:
            for k, position in enumerate(positions):
                access.values[k] = self.values[position]
            access.set()


class TextAccess(Discretes):
    """fmi3GetString / fmi3SetString (str) or fmi3GetBinary / fmi3SetBinary (bytes) of a fixed list of scalars, through
    fmpy (a text is copied at every call: no hot path)."""

    def __init__(self, slave: FmuSlave3, vrs: list, storage: str, write: bool):
        self.slave, self.kind, self.n = slave, storage, len(vrs)
        self.what = f"fmi3{'Set' if write else 'Get'}{storage}"
        self.value_references = list(vrs)
        self.values = [b"" if storage == "Binary" else ""] * max(1, self.n)
        self._function = getattr(slave.fmu, f"{'set' if write else 'get'}{storage}")
        self.write = write

    def get(self) -> list:
        self.slave.log.clear()
        try:
            got = self._function(self.value_references)
        except FMICallException as error:
            self.slave.fail(self.what, error.status)
        self.values[: self.n] = [bytes(v) if self.kind == "Binary" else
                                 (v.decode("utf-8") if isinstance(v, bytes) else str(v)) for v in got]
        return self.values[: self.n]

    def set(self) -> None:
        self.slave.log.clear()
        try:
            self._function(self.value_references, self.values[: self.n])
        except FMICallException as error:
            self.slave.fail(self.what, error.status)
