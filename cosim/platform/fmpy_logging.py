"""One process-wide FMI 2.0 logger for every instance, routed by instance name.

An FMU's message is a printf format, but nothing tells the host how many arguments came with it, so expanding it
(what fmpy's native logger proxy does with vsnprintf) lets the FMU crash the host: "%s" or "%n" without an argument
reads or writes through whatever a register holds. The message is therefore never passed to a formatter: the
callback takes the fixed arguments only (ignoring the variadic ones is safe in every C calling convention) and shows
the format as written, with "%%" read as "%" (FMUs that escape their text, as this project's do, read naturally).
"""
from __future__ import annotations

from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

_LOGS: dict[str, object] = {}


def message_text(message: bytes | None) -> str:
    """An FMU's log message as shown: its format as written (no argument substituted), "%%" read as "%"."""
    return (message or b"").decode("utf-8", "replace").replace("%%", "%")


def _route_log(_env, instance, status, _category, message):
    try:
        log = _LOGS.get(instance.decode("utf-8", "replace") if instance else "")
        if log is not None:
            log.append((status, message_text(message)))
    except BaseException:  # noqa: BLE001 - an exception must not unwind through the FMU's C frames
        pass


def logging_callbacks(instance_name: str, sink) -> fmi2CallbackFunctions:
    """The process's shared FMI callbacks; messages of `instance_name` are appended to `sink` as (status, text).

    Any host code in this process that instantiates FMUs through fmpy should use this rather than fmpy's default
    callbacks, whose logger proxy formats the FMU's message with arguments that may not be there."""
    _LOGS[instance_name] = sink
    return _CALLBACKS


_CALLBACKS = fmi2CallbackFunctions()
_LOGGER = fmi2CallbackLoggerTYPE(_route_log)  # fixed arguments only: the variadic ones are never read
_CALLBACKS.logger = _LOGGER
_CALLBACKS.allocateMemory = defaultCallbacks.allocateMemory
_CALLBACKS.freeMemory = defaultCallbacks.freeMemory


def forget_log(instance_name: str, sink) -> None:
    """Stop routing `instance_name`'s messages to `sink` (when it is still the one registered)."""
    if _LOGS.get(instance_name) is sink:
        del _LOGS[instance_name]
