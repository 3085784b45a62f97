"""Reuse of healthy pythonfmu instances across runs: fmi2Reset instead of fmi2FreeInstance + fmi2Instantiate.

pythonfmu 0.7.0's fmi2Instantiate re-executes the slave's module source to find its class and never releases
what it finds (a new class object with all its functions, about 25 kB per instance), and it inserts the FMU's
resources folder into sys.path once per instance. Its fmi2Reset only creates a new object of the class it already
holds, which per FMI 2.0 puts the slave in the state right after fmi2Instantiate (every variable at its start
value). So a run that ended healthy hands its instances to this pool (after fmi2Terminate and fmi2Reset), and the
next run of the same FMU file under the same instance name takes them instead of instantiating: repeated runs in
one process (API loops, sweeps) allocate no new instance at all.

The same reuse spares a C FMU its fmi2FreeInstance + fmi2Instantiate (and its setup in the host) per run, but only
where fmi2Reset is trusted to restore the start state (`reset_trusted`): pythonfmu FMUs, this project's native twins
(cosim.fmus.native_build writes generationTool "phd-cosim native twin ..."; their fmi2Reset releases the model and
sets every start value again), and FMUs the user names in PHD_COSIM_TRUST_RESET (model identifiers, comma-separated).
Other C FMUs are freed after each run: some third-party FMUs implement fmi2Reset as a no-op, and a reused instance
would then start where the last run ended. Only instances whose every call returned OK or Warning are pooled. Turn it off with SimulationConfig(reuse_instances=False) or the environment variable
PHD_COSIM_REUSE_INSTANCES=0; free_pooled_instances() frees what the pool holds (it also runs at interpreter exit).
"""
from __future__ import annotations

import os
import re
import threading
from collections import OrderedDict

ENV = "PHD_COSIM_REUSE_INSTANCES"
TRUST_ENV = "PHD_COSIM_TRUST_RESET"
NATIVE_TWIN_TOOL = "phd-cosim native twin"  # how cosim.fmus.native_build's model descriptions begin generationTool
MAX_PER_KEY = 8   # instances of one FMU under one name (a system rarely holds more at once)
MAX_TOTAL = 64    # all pooled instances; the least recently returned are freed first

_lock = threading.Lock()
_pool: "OrderedDict[tuple, list]" = OrderedDict()  # key -> fmpy FMU2Slave objects, reset, ready to initialize


_C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_ON, _OFF = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def reuse_enabled(requested: bool = True) -> bool:
    """Whether instances are reused: `requested` (SimulationConfig.reuse_instances) and not turned off by
    PHD_COSIM_REUSE_INSTANCES=0 (or false/no/off); ValueError names any other value of the variable."""
    value = os.environ.get(ENV, "1")
    if value.strip().lower() not in _ON + _OFF:
        raise ValueError(f"environment variable {ENV} = {value!r} is not allowed; use 1 or 0 (also true/false, "
                         "yes/no, on/off)")
    return bool(requested) and value.strip().lower() in _ON


def is_native_twin(md) -> bool:
    """Built by cosim.fmus.native_build (its generationTool): this project's C twin, whose fmi2Terminate, fmi2Reset
    and fmi2FreeInstance are straight-line C that returns (no wait, no I/O)."""
    return str(getattr(md, "generationTool", "") or "").startswith(NATIVE_TWIN_TOOL)


def reset_trusted(md, pythonfmu: bool) -> bool:
    """Whether fmi2Reset of the FMU with model description `md` is trusted to restore its start state: pythonfmu
    FMUs (`pythonfmu`), this project's native twins, and the model identifiers PHD_COSIM_TRUST_RESET lists;
    ValueError names the variable when a listed name is not a C identifier."""
    if pythonfmu or is_native_twin(md):
        return True
    return md.coSimulation.modelIdentifier in trusted_identifiers()


def trusted_identifiers() -> frozenset:
    """The model identifiers PHD_COSIM_TRUST_RESET lists (comma-separated; empty or unset: none)."""
    text = os.environ.get(TRUST_ENV, "")
    names = [name.strip() for name in text.split(",") if name.strip()]
    for name in names:
        if not _C_IDENTIFIER.fullmatch(name):
            raise ValueError(f"environment variable {TRUST_ENV} = {text!r} is not allowed: {name!r} is not a model "
                             "identifier; list model identifiers (letters, digits, '_'), comma-separated")
    return frozenset(names)


def take(key: tuple):
    """A pooled instance for `key` (the caller now owns it), or None."""
    with _lock:
        instances = _pool.get(key)
        if not instances:
            return None
        fmu = instances.pop()
        if not instances:
            del _pool[key]
        return fmu


def give(key: tuple, fmu) -> None:
    """Keep the reset instance `fmu` for the next run under `key`; frees the oldest ones beyond the bounds."""
    evicted = []
    with _lock:
        instances = _pool.setdefault(key, [])
        instances.append(fmu)
        _pool.move_to_end(key)
        if len(instances) > MAX_PER_KEY:
            evicted.append(instances.pop(0))
        while sum(map(len, _pool.values())) > MAX_TOTAL:
            oldest_key, oldest = next(iter(_pool.items()))
            evicted.append(oldest.pop(0))
            if not oldest:
                del _pool[oldest_key]
    for old in evicted:
        _free(old)


def pooled_count() -> int:
    """Number of instances the pool holds."""
    with _lock:
        return sum(map(len, _pool.values()))


def pooled_names() -> list[str]:
    """The instance name of every pooled instance (one entry per instance)."""
    with _lock:
        return [key[-1] for key, group in _pool.items() for _ in group]


def free_pooled_instances() -> int:
    """fmi2FreeInstance on every pooled instance (they are healthy and reset); returns how many were freed."""
    with _lock:
        instances = [fmu for group in _pool.values() for fmu in group]
        _pool.clear()
    for fmu in instances:
        _free(fmu)
    return len(instances)


def _free(fmu) -> None:
    try:
        fmu.freeInstance()
    except Exception:  # noqa: BLE001 - freeing the others matters more
        pass


__all__ = ["ENV", "TRUST_ENV", "free_pooled_instances", "is_native_twin", "pooled_count", "pooled_names",
           "reset_trusted",
           "reuse_enabled"]
