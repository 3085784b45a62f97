"""One process-wide FMI 2.0 logger for every instance, routed by instance name (fmpy's logger proxy is global)."""
from __future__ import annotations

import ctypes

from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

# fmpy's native logger proxy keeps one Python logger for the whole process, so every instance shares one callback
# structure and the messages are routed by instance name.
_LOGS: dict[str, object] = {}


def _route_log(_env, instance, status, _category, message):
    log = _LOGS.get(instance.decode("utf-8", "replace") if instance else "")
    if log is not None:
        log.append((status, message.decode("utf-8", "replace")))


def logging_callbacks(instance_name: str, sink) -> fmi2CallbackFunctions:
    """The process's shared FMI callbacks; messages of `instance_name` are appended to `sink` as (status, text).

    Any host code in this process that instantiates FMUs through fmpy with its own logger should use this, since
    fmpy's proxy would route every instance's messages to whichever logger was registered last."""
    _LOGS[instance_name] = sink
    return _CALLBACKS


_CALLBACKS = fmi2CallbackFunctions()
_LOGGER = fmi2CallbackLoggerTYPE(_route_log)
_CALLBACKS.logger = _LOGGER
_CALLBACKS.allocateMemory = defaultCallbacks.allocateMemory
_CALLBACKS.freeMemory = defaultCallbacks.freeMemory
addLoggerProxy(ctypes.byref(_CALLBACKS))


def forget_log(instance_name: str, sink) -> None:
    """Stop routing `instance_name`'s messages to `sink` (when it is still the one registered)."""
    if _LOGS.get(instance_name) is sink:
        del _LOGS[instance_name]
