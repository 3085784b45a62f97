"""A quick look at a loaded system or signals file, without pydantic: True only where the file's schema
(cosim.formats.system_schema, cosim.formats.signals_schema) surely accepts the data. False means "ask the schema", which
then accepts the file or words its first problem as ever, so every message stays the schema's.

Why: importing pydantic and building the schema's validators costs about 0.1 s, a fifth of a short run of the
standard loop from the shell, and a file that is fine needs none of it. The look is strict where the schema is
(exact types: a bool is no number, keys are text, every number finite) and stricter where that is simpler (a
value the schema converts, such as a whole float for an integer, is left to it), so it never passes what the
schema refuses; tests/formats/test_a_plain_look_passes_only_what_the_schema_passes.py checks that against the
schema on generated files. Where a schema changes, change this module too (the test compares their keys).
"""
from __future__ import annotations

import math

MAX_TABLE_POINTS = 10_000_000  # entries of an inline table's times and values (cosim.formats.signals_schema)
MAX_STEP_MULTIPLE = 2 ** 31 - 1  # larger ones are left to the schema

SYSTEM_KEYS = {"components", "connections", "signals", "record", "experiment"}
COMPONENT_KEYS = {"fmu", "start", "step_multiple", "interface", "event_mode"}
CONNECTION_KEYS = {"from", "to", "gain", "offset"}
SIGNALS_FILE_KEYS = {"signals", "record", "experiment"}
INTERFACES = ("co-simulation", "model-exchange")
EXPERIMENT_POSITIVE = {"step", "output_interval", "atol", "rk4_step"}  # > 0 [s or the atol's unit]
EXPERIMENT_NUMBERS = {"start_time", "stop_time"}
# kind -> (required keys, optional keys) of each signal (cosim.formats.signals_schema's models)
SIGNAL_KEYS = {
    "constant": ({"value"}, set()),
    "step": ({"time", "after"}, {"before"}),
    "ramp": ({"slope"}, {"start_time", "offset", "duration"}),
    "sine": ({"amplitude", "omega"}, {"phase", "offset", "start_time"}),
    "chirp": ({"amplitude", "omega0", "omega1", "duration"}, {"start_time", "sweep"}),
    "table": (set(), {"times", "values", "csv", "column", "interpolation"}),
}


def _number(value) -> bool:
    """An int or a float (never a bool), finite as a float."""
    if type(value) is float:
        return math.isfinite(value)
    if type(value) is int:
        try:
            return math.isfinite(value)
        except OverflowError:
            return False
    return False


def _mapping(value, keys, required=()) -> bool:
    """A dict whose keys are text, all among `keys`, with every required one."""
    return type(value) is dict and all(type(k) is str and k in keys for k in value) and \
        all(k in value for k in required)


def _texts(value) -> bool:
    return type(value) is list and all(type(v) is str for v in value)


def qualified(name) -> bool:
    """component.variable, both parts non-empty: what both the system file and the signals file accept."""
    if type(name) is not str:
        return False
    component, dot, variable = name.partition(".")
    return bool(component and dot and variable)


def _non_empty_text(value) -> bool:
    return type(value) is str and bool(value.strip())


def _table(spec: dict) -> bool:
    if spec.get("interpolation", "hold") not in ("hold", "linear"):
        return False
    if "csv" in spec:
        return "times" not in spec and "values" not in spec and _non_empty_text(spec["csv"]) and \
            ("column" not in spec or _non_empty_text(spec["column"]))
    times, values = spec.get("times"), spec.get("values")
    if "column" in spec or type(times) is not list or type(values) is not list:
        return False
    if not 1 <= len(times) == len(values) <= MAX_TABLE_POINTS:
        return False
    if not all(map(_number, times)) or not all(map(_number, values)):
        return False
    return all(times[i - 1] <= times[i] for i in range(1, len(times)))


def _signal(spec) -> bool:
    if type(spec) is not dict or type(spec.get("kind")) is not str or spec["kind"] not in SIGNAL_KEYS:
        return False
    kind = spec["kind"]
    required, optional = SIGNAL_KEYS[kind]
    if not _mapping(spec, required | optional | {"kind"}, required):
        return False
    if kind == "table":
        return _table(spec)
    numbers = [v for k, v in spec.items() if k not in ("kind", "sweep")]
    if not all(map(_number, numbers)):
        return False
    if kind == "ramp" and spec.get("duration", 0) < 0:
        return False
    if kind == "chirp":
        sweep = spec.get("sweep", "linear")
        if spec["duration"] <= 0 or sweep not in ("linear", "exponential"):
            return False
        if sweep == "exponential" and not (spec["omega0"] > 0 and spec["omega1"] > 0):
            return False
    return True


def _signals(value, input_name) -> bool:
    return value is None or (type(value) is dict and all(input_name(k) and _signal(v) for k, v in value.items()))


def _experiment(value) -> bool:
    if value is None:
        return True
    from cosim.master.algorithm_names import ALGORITHM_NAMES
    from cosim.master.integrators import SOLVERS

    keys = EXPERIMENT_NUMBERS | EXPERIMENT_POSITIVE | {"algorithm", "solver", "rtol"}
    if not _mapping(value, keys):
        return False
    for key, item in value.items():
        if key == "algorithm":
            ok = type(item) is str and item in ALGORITHM_NAMES
        elif key == "solver":
            ok = type(item) is str and item in SOLVERS
        elif key == "rtol":
            ok = _number(item) and 0 < item < 1
        else:
            ok = _number(item) and (key not in EXPERIMENT_POSITIVE or item > 0)
        if not ok:
            return False
    return True


def _system_name(name) -> bool:
    """A system file's 'component.variable' (cosim.formats.system_schema's Name), as the stricter signals-file
    form."""
    return qualified(name)


def _component(spec) -> bool:
    if not _mapping(spec, COMPONENT_KEYS, ("fmu",)) or type(spec["fmu"]) is not str:
        return False
    start = spec.get("start")
    if start is not None and not (type(start) is dict and all(
            type(k) is str and (type(v) in (bool, str) or _number(v)) for k, v in start.items())):
        return False
    multiple = spec.get("step_multiple", 1)
    if type(multiple) is not int or not 1 <= multiple <= MAX_STEP_MULTIPLE:
        return False
    if "interface" in spec and spec["interface"] not in INTERFACES:
        return False
    return spec.get("event_mode") is None or type(spec["event_mode"]) is bool


def _connection(spec) -> bool:
    return _mapping(spec, CONNECTION_KEYS, ("from", "to")) and _system_name(spec["from"]) and \
        _system_name(spec["to"]) and all(_number(spec[k]) for k in ("gain", "offset") if k in spec)


def plainly_valid_system(data) -> bool:
    """True only when the system file's schema (cosim.formats.system_schema.SystemSpec) surely accepts `data`."""
    if not _mapping(data, SYSTEM_KEYS, ("components",)):
        return False
    components, connections, record = data["components"], data.get("connections"), data.get("record")
    return (type(components) is dict and len(components) >= 1
            and all(type(k) is str and _component(v) for k, v in components.items())
            and (connections is None or (type(connections) is list and all(map(_connection, connections))))
            and _signals(data.get("signals"), _system_name)
            and (record is None or _texts(record))
            and _experiment(data.get("experiment")))


def plainly_valid_signals_file(data) -> bool:
    """True only when the signals file's schema (cosim.formats.signals_schema.SignalsFile) surely accepts `data` (None,
    an empty file, is fine)."""
    if data is None:
        return True
    if not _mapping(data, SIGNALS_FILE_KEYS):
        return False
    record = data.get("record")
    return (_signals(data.get("signals"), qualified)
            and (record is None or (type(record) is list and all(map(qualified, record))
                                    and len(set(record)) == len(record)))
            and _experiment(data.get("experiment")))
