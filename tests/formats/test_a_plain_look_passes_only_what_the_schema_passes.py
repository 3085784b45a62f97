"""cosim.formats.plainly_valid lets a system or signals file skip pydantic only where the schema surely accepts it:
on generated files, near-valid ones with single odd values and unknown keys, whatever the plain look passes the
schema (SystemSpec, SignalsFile) passes too; every file the project ships passes the look (so a good file is read
without pydantic); and one case per constraint must fail the look. The keys both know are the same."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from cosim.formats import plainly_valid as plain
from cosim.formats.experiment_block import ExperimentSpec
from cosim.formats.signals_schema import KINDS, SignalsFile
from cosim.formats.system_schema import ComponentSpec, ConnectionSpec, SystemSpec
from cosim.formats.yaml_files import load_yaml_file

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = settings(max_examples=3000, deadline=None, derandomize=True)

HUGE = 10 ** 309  # an int too large for a float
HASHABLE_ODD = [None, True, False, 0, 1, 2.5, math.nan, "", " ", "x", "a.b", ".a", "a.", "a..b", (1, 2)]
ODD = st.sampled_from([
    None, True, False, 0, 1, -1, 2, 2 ** 31, HUGE, 0.0, -0.0, 0.5, 1.0, -2.5, 1e-300, 1e308, math.inf,
    -math.inf, math.nan, "", " ", "x", "1.0", "a.b", ".a", "a.", "a..b", "gauss-seidel", "jacobi", "cvode", "rk4",
    "linear", "exponential", "hold", "co-simulation", "model-exchange", [], [1.0], [1, 2], [2, 1], {}, {"a": 1},
    {1: 2}, [None]])
def mostly(valid, odd=ODD) -> st.SearchStrategy:
    """`valid` about four times in five, else `odd`."""
    return st.integers(0, 4).flatmap(lambda i: valid if i else odd)


FINE = st.one_of(st.integers(-3, 3), st.floats(-10, 10))
NUMBER = mostly(FINE, st.one_of(st.floats(allow_nan=True, allow_infinity=True), ODD))
NAME = mostly(st.sampled_from(["plant.q", "ctrl.tau", "a.b.c", "ctrl.q_des"]),
              st.sampled_from(["x", ".a", "a.", 3, *HASHABLE_ODD]))
NUMBERS = st.one_of(st.lists(NUMBER, max_size=4), st.lists(st.floats(-1, 3), max_size=4).map(sorted), ODD)


EXTRA = st.sampled_from(["zzz", "kind", "fmu", "from", "time", 1])


def mapping(fields: dict, required=()) -> st.SearchStrategy:
    """Dicts of some of `fields` (the required ones mostly present) and now and then a key of another level."""
    optional = {k: v for k, v in fields.items() if k not in required}
    base = st.fixed_dictionaries({k: fields[k] for k in required}, optional=optional)
    return mostly(base, st.one_of(st.tuples(base, EXTRA, ODD).map(lambda t: {**t[0], t[1]: t[2]}),
                                  base.map(lambda d: {k: v for k, v in list(d.items())[1:]}), ODD))


SIGNAL_FIELDS = {key: NUMBER for keys in plain.SIGNAL_KEYS.values() for part in keys for key in part}
SIGNAL_FIELDS.update(times=NUMBERS, values=NUMBERS, csv=st.sampled_from(["t.csv", "", " ", 1]),
                     column=st.sampled_from(["u", "", 2]), sweep=st.sampled_from(["linear", "exponential", "log", 1]),
                     interpolation=st.sampled_from(["hold", "linear", "cubic", None]))
SIGNAL = st.one_of(st.sampled_from([*KINDS, *KINDS, "bogus", 1]).flatmap(lambda kind: st.fixed_dictionaries(
    {"kind": st.just(kind), **{k: SIGNAL_FIELDS[k] for k in plain.SIGNAL_KEYS.get(kind, ((), ()))[0]}},
    optional={k: SIGNAL_FIELDS[k] for k in (set(plain.SIGNAL_KEYS.get(kind, ((), ()))[1]) if kind != "table" else
                                               SIGNAL_FIELDS)} if kind in KINDS else dict(SIGNAL_FIELDS))),
                   st.fixed_dictionaries({"kind": st.sampled_from(list(KINDS))}, optional=dict(SIGNAL_FIELDS)), ODD)
EXPERIMENT = mapping({"start_time": NUMBER, "stop_time": NUMBER, "step": NUMBER, "output_interval": NUMBER,
                      "atol": NUMBER, "rtol": NUMBER, "rk4_step": NUMBER,
                      "algorithm": mostly(st.sampled_from(["gauss-seidel", "jacobi"]), st.sampled_from(["nope", None])),
                      "solver": mostly(st.sampled_from(["cvode", "rk4"]), st.sampled_from(["lsoda", None]))})
START = mostly(st.dictionaries(mostly(st.sampled_from(["J", "k", "law"]), st.sampled_from(HASHABLE_ODD)),
                               st.one_of(NUMBER, st.sampled_from(["text", True])), max_size=3))
COMPONENT = mapping({"fmu": mostly(st.just("A.fmu")), "start": START, "step_multiple": mostly(st.integers(0, 3)),
                     "interface": mostly(st.sampled_from(["co-simulation", "model-exchange"]),
                                         st.sampled_from(["other", None])),
                     "event_mode": mostly(st.booleans())}, required=("fmu",))
CONNECTION = mapping({"from": NAME, "to": NAME, "gain": NUMBER, "offset": NUMBER}, required=("from", "to"))
SIGNALS = mostly(st.dictionaries(NAME, SIGNAL, max_size=2))
RECORD = mostly(st.lists(NAME, max_size=3))
SYSTEM = mapping({"components": mostly(st.dictionaries(mostly(st.sampled_from(["ctrl", "plant"]),
                                                              st.sampled_from(HASHABLE_ODD)), COMPONENT, min_size=1,
                                                       max_size=2), st.one_of(st.just({}), ODD)),
                  "connections": mostly(st.lists(CONNECTION, max_size=2)), "signals": SIGNALS,
                  "record": RECORD, "experiment": EXPERIMENT}, required=("components",))
SIGNALS_FILE = mapping({"signals": SIGNALS, "record": RECORD, "experiment": EXPERIMENT})


def schema_accepts(model, data) -> bool:
    try:
        model.model_validate(data)
    except ValidationError:
        return False
    return True


@SETTINGS
@given(SYSTEM)
def test_what_the_look_passes_in_a_system_file_the_schema_passes(data):
    if plain.plainly_valid_system(data):
        assert schema_accepts(SystemSpec, data), data


@SETTINGS
@given(SIGNALS_FILE)
def test_what_the_look_passes_in_a_signals_file_the_schema_passes(data):
    if plain.plainly_valid_signals_file(data):
        assert data is None or schema_accepts(SignalsFile, data), data


def shipped_system_files() -> list[Path]:
    files = [p for p in sorted((ROOT / "examples").rglob("*.yaml")) if "components" in (load_yaml_file(p) or {})]
    assert files, "the examples hold system files"
    return files


@pytest.mark.parametrize("path", shipped_system_files(), ids=lambda p: p.name)
def test_every_shipped_system_file_passes_the_look(path):
    data = load_yaml_file(path)
    assert schema_accepts(SystemSpec, data)
    assert plain.plainly_valid_system(data)


GOOD = {"components": {"ctrl": {"fmu": "C.fmu", "start": {"k": 30.0, "law": 2, "on": True, "s": "t"}},
                       "plant": {"fmu": "P.fmu", "step_multiple": 2, "interface": "co-simulation"}},
        "connections": [{"from": "plant.q", "to": "ctrl.q", "gain": 2, "offset": -1.5}],
        "signals": {"ctrl.q_des": {"kind": "chirp", "amplitude": 1, "omega0": 1.0, "omega1": 9.0, "duration": 2,
                                   "sweep": "exponential"},
                    "ctrl.u": {"kind": "table", "times": [0, 1, 1], "values": [1.0, 2.0, 3.0]},
                    "ctrl.v": {"kind": "table", "csv": "t.csv", "column": "v", "interpolation": "linear"},
                    "ctrl.w": {"kind": "ramp", "slope": 1.0, "duration": 0}},
        "record": ["plant.*"],
        "experiment": {"stop_time": 2, "step": 1e-3, "algorithm": "jacobi", "solver": "rk4", "rtol": 1e-4}}


def changed(path: tuple, value) -> dict:
    """GOOD with the value at `path` replaced (value ... : the key removed)."""
    import copy

    data = copy.deepcopy(GOOD)
    *parents, last = path
    target = data
    for key in parents:
        target = target[key]
    if value is ...:
        del target[last]
    else:
        target[last] = value
    return data


# one case per constraint the look must see: each must fail the look and the schema
REFUSED = [
    (("components",), {}), (("components", "ctrl", "fmu"), ...), (("components", "ctrl", "fmu"), 3),
    (("components", "ctrl", "start", "k"), math.inf), (("components", "ctrl", "start", "k"), None),
    (("components", "plant", "step_multiple"), 0), (("components", "plant", "step_multiple"), True),
    (("components", "plant", "interface"), "both"), (("components", "plant", "event_mode"), "yes"),
    (("components", "plant", "colour"), "red"), (("connections", 0, "to"), "q"),
    (("connections", 0, "to"), ".q"), (("connections", 0, "gain"), math.nan), (("connections", 0, "from"), ...),
    (("signals", "ctrl.q_des", "omega0"), 0.0), (("signals", "ctrl.q_des", "duration"), 0),
    (("signals", "ctrl.q_des", "kind"), "chrip"), (("signals", "ctrl.u", "times"), [0, 2, 1]),
    (("signals", "ctrl.u", "values"), [1.0, 2.0]), (("signals", "ctrl.u", "csv"), "t.csv"),
    (("signals", "ctrl.u", "column"), "u"), (("signals", "ctrl.v", "column"), ""),
    (("signals", "ctrl.v", "interpolation"), "cubic"), (("signals", "ctrl.w", "duration"), -1),
    (("signals", "ctrl.w", "slope"), False), (("signals", "ctrlw"), {"kind": "constant", "value": 1}),
    (("record",), "plant.q"), (("experiment", "step"), 0), (("experiment", "rtol"), 1),
    (("experiment", "algorithm"), "newton"), (("experiment", "solver"), None), (("experiment", "stop"), 1),
    (("extra",), 1),
]


def test_a_good_file_passes_the_look_and_each_broken_constraint_fails_it():
    assert schema_accepts(SystemSpec, GOOD) and plain.plainly_valid_system(GOOD)
    for path, value in REFUSED:
        data = changed(path, value)
        assert not schema_accepts(SystemSpec, data), path
        assert not plain.plainly_valid_system(data), path


def test_the_look_knows_the_schemas_keys():
    def keys(model):
        return {field.alias or name for name, field in model.model_fields.items()}

    assert keys(SystemSpec) == plain.SYSTEM_KEYS and keys(SignalsFile) == plain.SIGNALS_FILE_KEYS
    assert keys(ComponentSpec) == plain.COMPONENT_KEYS and keys(ConnectionSpec) == plain.CONNECTION_KEYS
    assert keys(ExperimentSpec) == plain.EXPERIMENT_NUMBERS | plain.EXPERIMENT_POSITIVE | {"algorithm", "solver",
                                                                                           "rtol"}
    for kind, model in KINDS.items():
        required, optional = plain.SIGNAL_KEYS[kind]
        assert {k for k, f in model.model_fields.items() if f.is_required()} - {"kind"} == required, kind
        assert keys(model) - {"kind"} == required | optional, kind
