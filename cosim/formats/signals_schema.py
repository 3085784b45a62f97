"""The signals file's schema: every kind's fields typed and ranged, unknown keys refused with close candidates.

check_signals_data(data, where) refuses, in one line naming the file and the key path, anything signal_from_dict
would choke on or silently misread (a string for a number, `record: plant.q` iterated letter by letter, a table
without times, ...). Numbers are finite except where infinity means something (a ramp's duration)."""
from __future__ import annotations

import math

from cosim.formats.yaml_files import describe, finite, is_number, unknown_keys

NUMBER, TEXT, NUMBERS = "number", "text", "numbers"
# kind -> field -> (type, required, check or None); check(value) -> None or what is allowed
POSITIVE = (lambda v: None if v > 0 else "> 0")
NON_NEGATIVE = (lambda v: None if v >= 0 else ">= 0")
FIELDS = {
    "constant": {"value": (NUMBER, True, None)},
    "step": {"time": (NUMBER, True, None), "after": (NUMBER, True, None), "before": (NUMBER, False, None)},
    "ramp": {"slope": (NUMBER, True, None), "start_time": (NUMBER, False, None), "offset": (NUMBER, False, None),
             "duration": ("duration", False, NON_NEGATIVE)},
    "sine": {"amplitude": (NUMBER, True, None), "omega": (NUMBER, True, None), "phase": (NUMBER, False, None),
             "offset": (NUMBER, False, None), "start_time": (NUMBER, False, None)},
    "chirp": {"amplitude": (NUMBER, True, None), "omega0": (NUMBER, True, None), "omega1": (NUMBER, True, None),
              "duration": (NUMBER, True, POSITIVE), "start_time": (NUMBER, False, None),
              "sweep": (("linear", "exponential"), False, None)},
    "table": {"times": (NUMBERS, False, None), "values": (NUMBERS, False, None), "csv": (TEXT, False, None),
              "column": (TEXT, False, None), "interpolation": (("hold", "linear"), False, None)},
}
MAX_TABLE_POINTS = 10_000_000


class SignalsFileError(ValueError):
    """A signals file cannot be used; the message is one line naming the file and the key."""


def _check_field(value, kind, check, key: str) -> str | None:
    if kind == NUMBER or kind == "duration":
        ok = is_number(value) and (math.isfinite(value) or (kind == "duration" and value == math.inf))
        if not ok:
            return f"{key}: must be a finite number, found {describe(value)}"
        allowed = check(value) if check else None
        return f"{key}: must be {allowed}, found {value!r}" if allowed else None
    if kind == TEXT:
        return None if isinstance(value, str) and value else f"{key}: must be text, found {describe(value)}"
    if kind == NUMBERS:
        if not isinstance(value, list) or not value:
            return f"{key}: must be a non-empty list of numbers, found {describe(value)}"
        if len(value) > MAX_TABLE_POINTS:
            return f"{key}: has {len(value)} points; at most {MAX_TABLE_POINTS}"
        for i, x in enumerate(value):
            if not finite(x):
                return f"{key}[{i}]: must be a finite number, found {describe(x)}"
        return None
    if value not in kind:  # a tuple of allowed words
        return f"{key}: must be one of {', '.join(kind)}, found {describe(value)}"
    return None


def check_signal(spec, key: str) -> str | None:
    """What is wrong with one signal specification (key: its path, e.g. 'signals.ctrl.q_des'), or None."""
    if not isinstance(spec, dict):
        return f"{key}: must be a mapping with a kind, e.g. {{kind: step, time: 0.5, after: 1.0}}, found " \
               f"{describe(spec)}"
    kind = spec.get("kind")
    if not isinstance(kind, str) or kind not in FIELDS:
        from cosim.formats.yaml_files import did_you_mean
        return f"{key}.kind: {describe(kind)} is not a signal kind{did_you_mean(kind, FIELDS)} (allowed: " \
               f"{', '.join(FIELDS)})"
    fields = FIELDS[kind]
    problem = unknown_keys({k: v for k, v in spec.items() if k != "kind"}, fields, f"{key}.")
    if problem:
        return problem
    for name, (field_kind, required, check) in fields.items():
        if name not in spec:
            if required:
                return f"{key}: a {kind} signal needs {name} (its fields: {', '.join(fields)})"
            continue
        problem = _check_field(spec[name], field_kind, check, f"{key}.{name}")
        if problem:
            return problem
    if kind == "chirp" and spec.get("sweep") == "exponential" and not (spec["omega0"] > 0 and spec["omega1"] > 0):
        return f"{key}: an exponential chirp needs omega0 > 0 and omega1 > 0, found {spec['omega0']!r}, " \
               f"{spec['omega1']!r}"
    if kind == "table":
        inline, from_csv = "times" in spec or "values" in spec, "csv" in spec
        if inline == from_csv:
            return f"{key}: a table needs times and values, or a csv file (with an optional column), not both"
        if inline:
            if "times" not in spec or "values" not in spec:
                return f"{key}: a table needs both times and values"
            if len(spec["times"]) != len(spec["values"]):
                return f"{key}: times has {len(spec['times'])} entries but values has {len(spec['values'])}"
            times = spec["times"]
            for i in range(1, len(times)):
                if times[i] < times[i - 1]:
                    return f"{key}.times[{i}]: {times[i]!r} is before {times[i - 1]!r}; times must not decrease"
        elif "column" in spec and not isinstance(spec["column"], str):
            return f"{key}.column: must be text"
    elif "column" in spec:
        return f"{key}.column: only a table read from csv has a column"
    return None


def check_signals_data(data, where: str) -> None:
    """SignalsFileError for the first problem of a loaded signals file."""
    if data is None:
        return
    if not isinstance(data, dict):
        raise SignalsFileError(f"{where}: a signals file is a mapping with the keys signals, record and experiment, found "
                               f"{describe(data)}")
    problem = unknown_keys(data, ("signals", "record", "experiment"), "")  # experiment: see cosim.formats.sources
    if problem:
        raise SignalsFileError(f"{where}: {problem}")
    signals = data.get("signals")
    if signals is not None:
        if not isinstance(signals, dict):
            raise SignalsFileError(f"{where}: signals: must be a mapping of input names (component.variable) to "
                                   f"signals, found {describe(signals)}")
        for target, spec in signals.items():
            if not (isinstance(target, str) and _qualified(target)):
                raise SignalsFileError(f"{where}: signals: {target!r} is not an input name of the form "
                                       "component.variable")
            problem = check_signal(spec, f"signals.{target}")
            if problem:
                raise SignalsFileError(f"{where}: {problem}")
    record = data.get("record")
    if record is not None:
        if not isinstance(record, list):
            raise SignalsFileError(f"{where}: record: must be a list of names, e.g. [plant.q, ctrl.tau], found "
                                   f"{describe(record)}")
        for i, name in enumerate(record):
            if not (isinstance(name, str) and _qualified(name)):
                raise SignalsFileError(f"{where}: record[{i}]: {describe(name)} is not a name of the form "
                                       "component.variable")
        if len(set(record)) != len(record):
            twice = next(n for n in record if record.count(n) > 1)
            raise SignalsFileError(f"{where}: record: {twice} is listed twice")


def _qualified(name: str) -> bool:
    component, dot, variable = name.partition(".")
    return bool(component and dot and variable)
