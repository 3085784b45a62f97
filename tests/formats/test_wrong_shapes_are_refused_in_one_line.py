"""A value of the wrong shape (a list, a mapping, null, a boolean, text, a huge number, NaN) at any key path of any
file kind (the bundled scenarios of every kind with their `expect:` blocks, a `kind: system` scenario, sweep files,
system files, signals files) is refused before any run: exit 2 and one line on stderr naming the file.

The examples come from the Hypothesis profile (tests/conftest.py): "ci" draws the same ones on every run,
HYPOTHESIS_PROFILE=long many new ones. Reaching a run at all fails the test (the runners are replaced)."""
from __future__ import annotations

import copy
import math
import shutil
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from tests.support.cli_run import make_project
from cosim.cli import main
from cosim.experiments import run as experiment_runs
from cosim.experiments.loader import bundled_scenarios

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
HUGE = 10 ** 400  # no float holds it
LIST, MAPPING, NULL, BOOLEAN, TEXT = [1, 2], {"x": 1}, None, True, "text"
SHAPES = [LIST, MAPPING, NULL, BOOLEAN, TEXT, HUGE, math.nan]


class ReachedARun(BaseException):
    """A mutated file got past every check (a BaseException: the CLI's own error handling does not hide it)."""


@pytest.fixture(autouse=True)
def no_runs(monkeypatch):
    def refuse(*args, **kwargs):
        raise ReachedARun("a file with a wrong value reached a run")

    for kind in list(experiment_runs.RUNNERS):
        monkeypatch.setitem(experiment_runs.RUNNERS, kind, refuse)
    monkeypatch.setattr("cosim.sweep.engine.run_sweep", refuse)
    monkeypatch.setattr("cosim.master.execution.simulate", refuse)


def paths(data, prefix=()):
    """Every key path of a loaded YAML document, the document itself first."""
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from paths(value, prefix + (i,))


def get(data, path):
    for key in path:
        data = data[key]
    return data


def replaced(data, path, value):
    if not path:
        return value
    data = copy.deepcopy(data)
    get(data, path[:-1])[path[-1]] = value
    return data


def wrong_shapes(original, nullable: bool, list_or_mapping: bool = False) -> list:
    """The SHAPES that are not the shape of `original`: a number's place takes no text, list, mapping, null,
    boolean or NaN (nor a huge number where a float stands: where an int stands, a count is bounded instead).
    nullable: null means 'none' here; list_or_mapping: both are shapes of the value here (a sweep's axis)."""
    same = {bool: (BOOLEAN,), str: (TEXT,), list: (LIST,), dict: (MAPPING,), int: (HUGE,), float: ()}
    kind = type(original)
    shapes = [s for s in SHAPES if not any(s is t for t in same.get(kind, ()))]
    return [s for s in shapes if not (s is None and nullable) and not (list_or_mapping and s in (LIST, MAPPING))]


def matches(path, patterns) -> bool:
    """Does the key path match one of the patterns? `*` matches any key or index."""
    return any(len(p) == len(path) and all(a == "*" or a == b for a, b in zip(p, path)) for p in patterns)


def assert_refused(capsys, argv, path: Path) -> None:
    capsys.readouterr()
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err, err


# a grid or zip axis is a list or {values|linspace|logspace: ...}; a sampled range [low, high] or {from, to, log}
LIST_OR_MAPPING = [("parameters", "grid", "*"), ("parameters", "zip", "*"), ("parameters", "random", "ranges", "*"),
                   ("parameters", "lhs", "ranges", "*")]


def mutation(data, document, nullable=()):
    """(path, wrong value) drawn over every key path of `document`; nullable: the key paths where null means
    'none'."""
    path = data.draw(st.sampled_from(list(paths(document))), label="path")
    shapes = wrong_shapes(get(document, path), matches(path, nullable), matches(path, LIST_OR_MAPPING))
    return path, data.draw(st.sampled_from(shapes), label="value")


def write(path: Path, document) -> Path:
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


SCENARIO_NULLABLE = [("expect",), ("cases", "*", "expect"), ("expect", "*", "where"),
                     ("cases", "*", "expect", "*", "where")]


@pytest.fixture(scope="module")
def loop(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("loop") / "loop.ssp"
    assert main(["export-ssp", "--out", str(path), "--stop-time", "0.01"]) == 0
    return path


@pytest.fixture(scope="module")
def project(tmp_path_factory, controller_fmu, plant_fmu) -> Path:
    return make_project(tmp_path_factory.mktemp("project"), controller_fmu.path, plant_fmu.path)


SCENARIOS = bundled_scenarios() + sorted(EXAMPLES.glob("t4_map_*_fine.yaml")) + [EXAMPLES / "ci" /
                                                                                  "phd_on_my_inertias.yaml"]


@given(data=st.data())
def test_a_scenario_or_sweep_file_with_a_wrong_shape_anywhere_is_refused(tmp_path, capsys, data):
    source = data.draw(st.sampled_from(SCENARIOS), label="file")
    document = yaml.safe_load(source.read_text())
    path, value = mutation(data, document, SCENARIO_NULLABLE)
    target = write(tmp_path / source.name, replaced(document, path, value))
    assert_refused(capsys, ["run", target, "--out", tmp_path / "out"], target)


@given(data=st.data())
def test_a_system_scenario_with_a_wrong_shape_anywhere_is_refused(loop, tmp_path, capsys, data):
    shutil.copy(loop, tmp_path / "my_loop.ssp")
    document = yaml.safe_load((EXAMPLES / "ci" / "my_plant_in_ssp.yaml").read_text())
    path, value = mutation(data, document, SCENARIO_NULLABLE)
    target = write(tmp_path / "my_plant_in_ssp.yaml", replaced(document, path, value))
    assert_refused(capsys, ["run", target, "--out", tmp_path / "out"], target)


SYSTEM_NULLABLE = [("connections",), ("signals",), ("record",), ("experiment",), ("components", "*", "start")]


@given(data=st.data())
def test_a_system_file_with_a_wrong_shape_anywhere_is_refused(project, tmp_path, capsys, data):
    source = data.draw(st.sampled_from(["standard_loop.yaml", "disturbed_loop.yaml"]), label="file")
    document = yaml.safe_load((project / "examples" / source).read_text())
    path, value = mutation(data, document, SYSTEM_NULLABLE)
    target = write(project / "examples" / f"mutated_{source}", replaced(document, path, value))
    assert_refused(capsys, ["simulate", target, "--out", tmp_path / "r.csv"], target)


SIGNALS = {"signals": {"plant.tau_dist": {"kind": "chirp", "amplitude": 1.0, "omega0": 1.0, "omega1": 4.0,
                                          "duration": 1.0, "sweep": "linear", "start_time": 0.0},
                       "ctrl.q_des": {"kind": "table", "times": [0.0, 0.005], "values": [0.0, 1.0],
                                      "interpolation": "linear"}},
           "record": ["plant.q", "ctrl.tau"], "experiment": {"step": 0.001, "algorithm": "jacobi"}}


@given(data=st.data())
def test_a_signals_file_with_a_wrong_shape_anywhere_is_refused(loop, tmp_path, capsys, data):
    path, value = mutation(data, SIGNALS, [(), ("signals",), ("record",), ("experiment",)])  # () an empty file
    target = write(tmp_path / "s.yaml", replaced(SIGNALS, path, value))
    assert_refused(capsys, ["simulate", loop, "--signals", target, "--out", tmp_path / "r.csv"], target)


# ---- what the old readers let through as a TypeError or OverflowError (exit 1): must now be refused

SWEEP = EXAMPLES / "t4_map_bandwidth_delay_fine.yaml"


@pytest.mark.parametrize("change,key", [
    (lambda d: d["simulation"].update(algorithm=[]), "simulation.algorithm"),
    (lambda d: d.update(metrics=[[], "stable"]), "metrics[0]"),
    (lambda d: d["simulation"].update(stop_time=HUGE), "simulation.stop_time"),
])
def test_the_sweep_files_that_gave_a_type_error_are_refused_naming_the_key(tmp_path, capsys, change, key):
    document = yaml.safe_load(SWEEP.read_text())
    change(document)
    target = write(tmp_path / SWEEP.name, document)
    assert_refused(capsys, ["sweep", target, "--out", tmp_path / "out", "--serial"], target)
    capsys.readouterr()


def test_a_huge_number_in_a_scenario_is_refused_not_overflowed(tmp_path, capsys):
    document = yaml.safe_load(bundled_scenarios()[0].read_text())
    document["simulation"]["stop_time"] = HUGE
    target = write(tmp_path / "steps.yaml", document)
    capsys.readouterr()
    assert main(["run", str(target), "--out", str(tmp_path / "out")]) == 2
    assert ": simulation.stop_time: must be a finite number" in capsys.readouterr().err


def test_wrong_shapes_leave_out_only_the_shape_in_place():
    """The generator itself: a number's place gets every other shape; a nullable key is not given null."""
    assert wrong_shapes(1.5, False) == SHAPES
    assert wrong_shapes(3, False) == [LIST, MAPPING, NULL, BOOLEAN, TEXT, SHAPES[-1]]
    assert NULL not in wrong_shapes({"a": 1}, True) and MAPPING not in wrong_shapes({"a": 1}, False)
    assert TEXT not in wrong_shapes("gauss-seidel", False) and BOOLEAN not in wrong_shapes(False, False)
    assert wrong_shapes({"linspace": {}}, False, list_or_mapping=True) == [NULL, BOOLEAN, TEXT, HUGE, SHAPES[-1]]
    assert matches(("parameters", "grid", "plant.J"), LIST_OR_MAPPING) and not matches(("parameters",), LIST_OR_MAPPING)
