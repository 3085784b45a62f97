"""The FMI 2.0 co-simulation adapter of cosim.master.fmu_interface: one instance over fmpy's low-level API, with
preallocated value-reference arrays, and its fmi2GetReal / fmi2SetReal / fmi2DoStep as NativeCalls.

Errors become SimulationError naming the component, the FMI function, the status and the simulation time.
"""
from __future__ import annotations

import ctypes
import os
import re
from collections import deque
from functools import partial

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Real, fmi2ValueReference

from cosim.errors import ConfigurationError, DiscardError, SimulationError, TerminateRequest
from cosim.master.dependencies import feedthrough
from cosim.master.fmi.files import open_fmu
from cosim.master.fmu_interface import Discretes, FmuInstance, NativeCalls, NativeStartCalls, Reals, StepWatch
from cosim.platform import instance_pool, signal_guard
from cosim.platform.fmpy_fast_load import FMU2SlaveFastLoad
from cosim.platform.fmpy_logging import forget_log, logging_callbacks
from cosim.platform.pythonfmu_exit import release_at_exit
from cosim.platform.pythonfmu_guards import ABANDONED, drop_repeated_path, guards_itself, is_pythonfmu
from cosim.platform.wording import article
from cosim.platform.working_directory import KeptDirectory

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
NATIVE_NAMES = {"get_real": "fmi2GetReal", "set_real": "fmi2SetReal", "do_step": "fmi2DoStep",
                "get_integer": "fmi2GetInteger", "get_boolean": "fmi2GetBoolean"}


class FmuSlave(FmuInstance):
    """Instantiates `fmu_path` as `name`; `reals_out(names)` / `reals_in(names)` give fast batched accessors."""

    KIND = "co-simulation"  # how messages name the interface

    def __init__(self, name: str, fmu_path, reuse: bool = True):
        """reuse: take a pooled instance of the same FMU file and name when there is one, and give this one back
        to the pool when it is freed healthy (cosim.platform.instance_pool: FMUs whose fmi2Reset is trusted)."""
        self.name = name
        self.kept = KeptDirectory()  # an FMU call that chdir()s is undone after it (cosim.platform.working_directory)
        self.md, self.unzipped = open_fmu(name, fmu_path)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.guarded, self.pythonfmu = guards_itself(self.unzipped), is_pythonfmu(self.unzipped)
        self.interface = self._interface_of(self.md)  # the model description's CoSimulation (ME: ModelExchange)
        self.reuse = self._reuse_allowed(reuse)
        self.ends_promptly = instance_pool.is_native_twin(self.md)  # its end cannot block: no bounded wait needed
        self.leaves_host_alone = self.ends_promptly  # this project's C: no chdir, no signal(): nothing to undo
        self.pool_key = (self.unzipped, self.md.guid, self.interface.modelIdentifier, name)
        self.log: deque = deque(maxlen=20)  # (status, message) of the instance's last log calls
        self.fmu = instance_pool.take(self.pool_key) if self.reuse else None
        self.reused = self.fmu is not None
        if self.reused:  # reset when it was given back: as if just instantiated; its messages now come here
            logging_callbacks(name, self.log)
        else:
            self._instantiate(name)
        self.component = self.fmu.component
        dll = self.fmu.dll  # hot-path calls go straight to the binary; fmpy's wrappers cost ~2.5 us a call
        self.raw_get_real, self.raw_set_real = dll.fmi2GetReal, dll.fmi2SetReal
        for f in (self.raw_get_real, self.raw_set_real):
            f.argtypes, f.restype = [ctypes.c_void_p, ctypes.POINTER(fmi2ValueReference), ctypes.c_size_t,
                                     ctypes.POINTER(fmi2Real)], ctypes.c_int
        self._bind_stepping(dll)
        self.raw_get_integer, self.raw_get_boolean = dll.fmi2GetInteger, dll.fmi2GetBoolean
        for f in (self.raw_get_integer, self.raw_get_boolean):
            f.argtypes, f.restype = [ctypes.c_void_p, ctypes.POINTER(fmi2ValueReference), ctypes.c_size_t,
                                     ctypes.POINTER(ctypes.c_int)], ctypes.c_int
        self._one_vr, self._one_real, self._one_int = (fmi2ValueReference * 1)(), (fmi2Real * 1)(), (ctypes.c_int * 1)()
        self.freed = False
        self.in_doubt = False     # a call ended in a Python exception: the instance's state is unknown
        self.initialized = False  # left initialization mode: fmi2Terminate is allowed
        self.broken = False       # a call returned Error or Fatal: nothing but (perhaps) fmi2FreeInstance
        self.failure = 0          # the worst status a call returned (3 Error, 4 Fatal)
        self.terminated = False   # the FMU asked to end the simulation (Discard with fmi2Terminated)
        self.no_prior_state = 1   # fmi2DoStep's noSetFMUStatePriorToCurrentPoint: 0 while a rollback may follow
        self.watch = StepWatch()  # a run hands its own to each instance
        if self.pythonfmu:
            release_at_exit(dll)  # defuses pythonfmu 0.7.0's double release at process exit
        self.time = 0.0

    @staticmethod
    def _interface_of(md):
        """The part of the model description this adapter runs (its modelIdentifier names the binary)."""
        return md.coSimulation

    def _reuse_allowed(self, reuse: bool) -> bool:
        """Whether this instance may be pooled and reset (cosim.platform.instance_pool)."""
        return instance_pool.reuse_enabled(reuse) and instance_pool.reset_trusted(self.md, self.pythonfmu)

    def _bind_stepping(self, dll) -> None:
        """The interface's hot-path functions, straight from the binary (co-simulation: fmi2DoStep)."""
        self._raw_do_step = dll.fmi2DoStep
        self._raw_do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        self._raw_do_step.restype = ctypes.c_int

    def _load(self, identifier: str, name: str):
        """fmpy's object for the binary (co-simulation: FMU2Slave, its library loaded once for all instances)."""
        # one loaded binary for all instances (FMI 2.0 allows it unless the FMU says otherwise); pythonfmu's
        # binaries load and unload as fmpy does (cosim.platform.pythonfmu_exit handles their exit)
        share = not self.pythonfmu and not self.md.coSimulation.canBeInstantiatedOnlyOncePerProcess
        return FMU2SlaveFastLoad(share=share, guid=self.md.guid, unzipDirectory=self.unzipped,
                                 modelIdentifier=identifier, instanceName=name)

    def _instantiate(self, name: str) -> None:
        identifier = self.interface.modelIdentifier
        try:
            self.fmu = self._load(identifier, name)
        except AttributeError as error:  # ctypes: "<library>: undefined symbol: fmi2DoStep" (Windows: "function
            named = re.findall(r"fmi2\w+", str(error))  # 'fmi2DoStep' not found")
            missing = named[-1] if named else " ".join(str(error).split())
            raise ConfigurationError(f"component {name!r}: binaries/{fmpy.platform}/{identifier}"
                                     f"{fmpy.sharedLibraryExtension} lacks the FMI 2.0 function {missing}, which "
                                     f"every {self.KIND} FMU must export") from None
        except OSError as error:  # dlopen refused it: not a library for this platform, or a missing dependency
            raise ConfigurationError(f"component {name!r}: binaries/{fmpy.platform}/{identifier}"
                                     f"{fmpy.sharedLibraryExtension} cannot be loaded: "
                                     f"{' '.join(str(error).split())}") from None
        finally:
            self._undo_host_changes(f"component {name!r}: loading its binary")  # a library constructor may chdir too
        try:
            self.fmu.instantiate(callbacks=logging_callbacks(name, self.log), loggingOn=True)
            self._drain_log_queue()
        except Exception:  # noqa: BLE001 - fmpy raises a bare Exception when fmi2Instantiate returns NULL
            forget_log(name, self.log)
            said = "; ".join(" ".join(text.split()) for _, text in self.log)
            raise ConfigurationError(f"component {name!r}: fmi2Instantiate failed" + (f": {said}" if said else ""))\
                from None
        finally:
            self._undo_host_changes(f"component {name!r}: fmi2Instantiate")
            if self.pythonfmu:
                drop_repeated_path(os.path.join(self.unzipped, "resources"))

    def _drain_log_queue(self) -> None:
        """pythonfmu 0.7.0 queues what a slave's __init__ logs (in fmi2Instantiate and again in fmi2Reset) until its
        next call, and its fmi2FreeInstance crashes the host when that queue is not empty: an fmi2GetReal of no
        variables right away delivers the messages (here, to `log`) and empties it."""
        if self.pythonfmu:
            vr, value = (fmi2ValueReference * 1)(), (fmi2Real * 1)()
            self.fmu.dll.fmi2GetReal(self.fmu.component, vr, 0, value)

    def _undo_host_changes(self, what: str) -> None:
        """After FMU code ran (`what`): the working directory put back if it moved, the tool's SIGINT/SIGTERM
        handlers armed again (cosim.platform.working_directory, cosim.platform.signal_guard). Not after this
        project's native twins, whose C calls neither chdir nor signal/sigaction: checking costs ~5 us a call, 8
        calls a sweep run."""
        if self.leaves_host_alone:
            return
        self.kept.restore(what)
        signal_guard.rearm()

    def direct_dependencies(self, initialization: bool) -> dict[str, set[str]]:
        return feedthrough(self.md, initialization)

    def native_calls(self) -> NativeCalls:
        """fmi2GetReal, fmi2SetReal, fmi2DoStep, fmi2GetInteger and fmi2GetBoolean of the loaded binary (read when
        asked: tests wrap them)."""
        return NativeCalls(getattr(self.component, "value", self.component) or 0, _address(self.raw_get_real),
                           _address(self.raw_set_real), _address(self._raw_do_step), _address(self.raw_get_integer),
                           _address(self.raw_get_boolean))

    def native_start_calls(self) -> NativeStartCalls | None:
        """This project's native twins only (their C changes nothing of the host, so no check is skipped): the
        functions of a run's start (cosim.master.compiled_start)."""
        if not self.leaves_host_alone:
            return None
        dll = self.fmu.dll
        names = ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
                 "fmi2SetInteger", "fmi2SetBoolean")
        return NativeStartCalls(*(_address(getattr(dll, name)) for name in names))

    def native_failed(self, call: str, status: int) -> None:
        self.fail(NATIVE_NAMES[call], status)

    def describe_stepping(self, t: float) -> str:
        return f"component {self.name!r} was stepping (fmi2DoStep at t = {t!r} s)"

    def _call(self, what: str, function, *args, undo: bool = True):
        """function(*args) with failures raised as SimulationError naming `what`; then (undo) the host's working
        directory and signal handlers checked (a caller that makes several calls in a row may check once after)."""
        self.log.clear()
        try:
            return function(*args)
        except FMICallException as error:
            self.fail(what, error.status)
        except BaseException:
            self.in_doubt = True
            raise
        finally:
            if undo:
                self._undo_host_changes(f"component {self.name!r}: {what}")

    def fail(self, what: str, status: int):
        """Raise SimulationError for `what` having returned `status` (> Warning), with the FMU's recent messages."""
        self.broken = self.broken or status >= 3
        self.failure = max(self.failure, status)
        said = "; ".join(" ".join(text.split()) for level, text in self.log if level >= 1)
        if status == 2 and what == "fmi2DoStep" and self.asks_to_terminate():
            self.terminated = True
            raise TerminateRequest(self.name, self.time, self.last_successful_time(self.time), said)
        label = STATUS[status] if 0 <= status < len(STATUS) else f"status {status}"
        error = DiscardError if status == 2 else SimulationError
        raise error(f"{self.name}: {what} returned {label} at t = {self.time!r} s" + (f": {said}" if said else ""))

    def set_start_values(self, values: dict) -> None:
        """One fmi2Set* call per value, in the given order, straight into the binary (Strings through fmpy); the
        working directory and the signal handlers are checked once after all of them (and after a failure)."""
        try:
            for name, value in values.items():
                v = self.variable(name)
                kind = v.type
                if kind == "Real":
                    self._set_one("fmi2SetReal", name, self.raw_set_real, self._one_real, v, float(value))
                elif kind in ("Integer", "Enumeration"):
                    self._set_one("fmi2SetInteger", name, self._raw_set_integer(), self._one_int, v, int(value))
                elif kind == "Boolean":
                    self._set_one("fmi2SetBoolean", name, self._raw_set_boolean(), self._one_int, v,
                                  1 if bool(value) else 0)
                elif kind == "String":
                    self.log.clear()
                    try:
                        self.fmu.setString([v.valueReference], [str(value)])
                    except FMICallException as error:
                        self.fail(f"fmi2SetString({name})", error.status)
                    except BaseException:
                        self.in_doubt = True
                        raise
                else:
                    raise ConfigurationError(f"{self.name}.{name} is {article(v.type)}; only numbers and text can be "
                                             "set")
        finally:
            self._undo_host_changes(f"component {self.name!r}: setting start values")

    def _set_one(self, function_name: str, name: str, function, buffer, variable, value) -> None:
        """`function`(component, [vr], 1, [value]) with `buffer` holding the value; a failure raised as _call does,
        naming `function_name(name)`."""
        self.log.clear()
        self._one_vr[0], buffer[0] = variable.valueReference, value
        try:
            status = function(self.component, self._one_vr, 1, buffer)
        except BaseException:
            self.in_doubt = True
            raise
        if status > 1:
            self.fail(f"{function_name}({name})", status)

    def _raw_set_integer(self):
        return self._raw_int_setter("fmi2SetInteger")

    def _raw_set_boolean(self):
        return self._raw_int_setter("fmi2SetBoolean")

    def _raw_int_setter(self, name: str):
        function = getattr(self.fmu.dll, name)
        if function.restype is not ctypes.c_int or tuple(function.argtypes or ()) != _INT_ARGS:
            function.argtypes, function.restype = _INT_ARGS, ctypes.c_int
        return function

    def enter_initialization(self, start_time: float) -> None:
        self.time = start_time
        try:
            self._call("fmi2SetupExperiment", self.fmu.setupExperiment, None, start_time, undo=False)
            self._call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode, undo=False)
        finally:
            self._undo_host_changes(f"component {self.name!r}: fmi2SetupExperiment or fmi2EnterInitializationMode")

    def exit_initialization(self) -> None:
        self._call("fmi2ExitInitializationMode", self.fmu.exitInitializationMode)
        self.initialized = True

    def reals_out(self, names) -> "RealAccess":
        return RealAccess(self, [self.variable(n).valueReference for n in names], names)

    def reals_in(self, names) -> "RealAccess":
        return RealAccess(self, [self.variable(n, "input").valueReference for n in names], names)

    def discretes_out(self, names) -> "DiscreteAccess":
        return self._discretes(names, None, write=False)

    def discretes_in(self, names) -> "DiscreteAccess":
        return self._discretes(names, "input", write=True)

    def _discretes(self, names, causality, write: bool) -> "DiscreteAccess":
        variables = [self.variable(n, causality) for n in names]
        kinds = {"Boolean" if v.type == "Boolean" else "Integer" for v in variables}
        if len(kinds) > 1:
            raise ConfigurationError(f"component {self.name!r}: {', '.join(names)} mix Boolean and Integer")
        return DiscreteAccess(self, [v.valueReference for v in variables], kinds.pop() if kinds else "Integer",
                              write)

    def do_step(self, t: float, h: float) -> None:
        """Step from t by h [s]; `time` is t while the call runs (errors name it) and t + h after it."""
        self.time = t
        self.watch.instance = self
        status = self._raw_do_step(self.component, t, h, self.no_prior_state)
        if status > 1:
            self.fail("fmi2DoStep", status)
        self.time = t + h

    def asks_to_terminate(self) -> bool:
        """After a Discard: fmi2GetBooleanStatus(fmi2Terminated), false when the FMU cannot say."""
        try:
            return bool(self.fmu.getBooleanStatus(3))  # fmi2Terminated
        except Exception:  # noqa: BLE001 - FMICallException or a missing function: it did not ask
            return False

    def last_successful_time(self, default: float) -> float:
        """fmi2GetRealStatus(fmi2LastSuccessfulTime) [s], or `default` when the FMU cannot say."""
        try:
            return float(self.fmu.getRealStatus(2))  # fmi2LastSuccessfulTime
        except Exception:  # noqa: BLE001
            return default

    @property
    def can_reset(self) -> bool:
        """Reuse on and fmi2Reset trusted (cosim.platform.instance_pool.reset_trusted): reset instead of freeing."""
        return self.reuse

    @property
    def can_vary_step(self) -> bool:
        return bool(self.md.coSimulation.canHandleVariableCommunicationStepSize)  # FMI 2.0's default: false

    @property
    def can_save_state(self) -> bool:
        return bool(self.interface.canGetAndSetFMUstate)

    def get_state(self):
        return self._call("fmi2GetFMUstate", self.fmu.getFMUstate)

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self.fmu.setFMUstate, state)

    def free_state(self, state) -> None:
        self._call("fmi2FreeFMUstate", self.fmu.freeFMUstate, state)

    @property
    def may_be_freed(self) -> bool:
        """Whether fmi2FreeInstance is safe: always before a failure; after fmi2Error (FMI 2.0 allows freeing) unless
        the FMU is an unguarded pythonfmu one; after fmi2Fatal (no call at all is allowed) only for FMUs that guard
        themselves against pythonfmu's double release (this project's, marked in their model description)."""
        if self.failure < 3 or self.guarded:
            return True
        return self.failure == 3 and not self.pythonfmu

    def free(self) -> None:
        """Terminate (when the FMI state machine allows it) and free the instance, or, when it may be reused
        (`reuse`, every call returned OK or Warning), reset it and give it to cosim.platform.instance_pool; safe to call
        twice.

        After Error or Fatal fmi2Terminate is never called. An instance that may not be freed (may_be_freed) is
        left allocated and kept referenced for the life of the process: pythonfmu 0.7.0 has already released an
        unguarded slave's Python objects, and freeing it (or calling into it at all) would crash the host."""
        if self.freed:
            return
        self.freed = True
        forget_log(self.name, self.log)
        if not self.may_be_freed:
            ABANDONED.append(self.fmu)
            return
        if self.initialized and not self.broken:
            self.ending = "fmi2Terminate"  # what cosim.master.instance_end names if the call never returns
            try:
                self.fmu.terminate()
            except FMICallException as error:
                self.failure = max(self.failure, error.status)  # freeing must still happen; no reuse
            finally:
                self._undo_host_changes(f"component {self.name!r}: fmi2Terminate")
        self.ending = "fmi2Reset"
        try:
            if self.reuse and self.failure == 0 and not self.in_doubt and self._reset():
                instance_pool.give(self.pool_key, self.fmu)
            elif self.may_be_freed:
                self.ending = "fmi2FreeInstance"
                self.fmu.freeInstance()
            else:  # fmi2Reset raised inside the slave: as after any Fatal of an unguarded pythonfmu slave
                ABANDONED.append(self.fmu)
        finally:
            self._undo_host_changes(f"component {self.name!r}: fmi2FreeInstance")

    def recycle(self) -> bool:
        """End this run of the instance so that the same object runs again (cosim.master.prepared_run): when reuse
        is on and trusted (`reuse`) and every call returned OK or Warning, fmi2Terminate (if initialized) and
        fmi2Reset: True, the instance as just instantiated. Otherwise, or when either call fails, free() as after
        any run (never pooled) and False."""
        if self.freed:
            return False
        healthy = self.reuse and not (self.failure or self.in_doubt or self.broken or self.terminated)
        reset = False
        try:
            if healthy and self.initialized:
                self.ending = "fmi2Terminate"
                try:
                    self.fmu.terminate()
                except FMICallException as error:
                    self.failure = max(self.failure, error.status)
                self.initialized = False  # terminated: free() must not terminate again
            if healthy and not self.failure:
                self.ending = "fmi2Reset"
                reset = self._reset()
        finally:
            if healthy:
                self._undo_host_changes(f"component {self.name!r}: fmi2Terminate or fmi2Reset")
        if reset:
            self.ending, self.time, self.no_prior_state = "", 0.0, 1
            self.log.clear()
            return True
        self.reuse = False  # whatever happened, this one is freed, not pooled
        self.free()
        return False

    def _reset(self) -> bool:
        """fmi2Reset; True when it returned OK or Warning (`failure` records anything worse)."""
        reset = self.fmu.dll.fmi2Reset
        if reset.restype is not ctypes.c_int or reset.argtypes is None:  # the same object for every instance
            reset.argtypes, reset.restype = [ctypes.c_void_p], ctypes.c_int
        status = reset(self.component)
        if status <= 1:  # (after a failed reset nothing more is called: see free)
            self._drain_log_queue()
        if status > 1:
            self.failure = max(self.failure, status)
        return status <= 1


_INT_ARGS = (ctypes.c_void_p, ctypes.POINTER(fmi2ValueReference), ctypes.c_size_t, ctypes.POINTER(ctypes.c_int))


def _address(function) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value


class RealAccess(Reals):
    """Get or set a fixed list of Real variables of one slave through preallocated ctypes arrays.

    `values` is the ctypes buffer, `bytes` the size of its first n values. The FMI call with all its arguments
    is bound once (functools.partial), which keeps the per-step cost to the call itself."""

    def __init__(self, slave: FmuSlave, vrs: list, names):
        self.slave, self.names, self.n = slave, list(names), len(vrs)
        self.vrs = (fmi2ValueReference * self.n)(*vrs)
        self.value_references = list(vrs)
        self.values = (fmi2Real * max(1, self.n))()
        self.bytes = ctypes.sizeof(fmi2Real) * self.n
        self._get = partial(slave.raw_get_real, slave.component, self.vrs, self.n, self.values)
        self._set = partial(slave.raw_set_real, slave.component, self.vrs, self.n, self.values)

    def get(self) -> "ctypes.Array":
        if self.n:
            status = self._get()
            if status > 1:
                self.slave.fail("fmi2GetReal", status)
        return self.values

    def set(self, values=None) -> None:
        """Send `values` (or, when None, what is already in `self.values`) to the FMU."""
        if self.n:
            if values is not None:
                self.values[: self.n] = values
            status = self._set()
            if status > 1:
                self.slave.fail("fmi2SetReal", status)


class DiscreteAccess(Discretes):
    """Get (or, with write=True, set) a fixed list of Integer or Boolean variables; values as Python ints."""

    def __init__(self, slave: FmuSlave, vrs: list, kind: str, write: bool = False):
        self.what = f"fmi2{'Set' if write else 'Get'}{kind}"
        if write:
            function = getattr(slave.fmu.dll, self.what)
            function.argtypes = [ctypes.c_void_p, ctypes.POINTER(fmi2ValueReference), ctypes.c_size_t,
                                 ctypes.POINTER(ctypes.c_int)]
            function.restype = ctypes.c_int
        else:  # the functions the compiled loop calls too (NativeCalls.get_integer / get_boolean)
            function = slave.raw_get_integer if kind == "Integer" else slave.raw_get_boolean
        self.slave, self.kind, self.n = slave, kind, len(vrs)
        self.vrs = (fmi2ValueReference * self.n)(*vrs)
        self.value_references = list(vrs)
        self.values = (ctypes.c_int * max(1, self.n))()
        self._call = partial(function, slave.component, self.vrs, self.n, self.values)

    def get(self) -> list[int]:
        status = self._call()
        if status > 1:
            self.slave.fail(self.what, status)
        return self.values[: self.n]

    def set(self) -> None:
        """Send what is in `values` to the FMU."""
        status = self._call()
        if status > 1:
            self.slave.fail(self.what, status)
