"""Every YAML file kind is read with the YAML 1.2 core schema (README: "YAML 1.2 numbers"): `017` is 17, not
octal 15; `0b11110`, `1_0`, `1:20` (base 60 in YAML 1.1), `yes`, `on` and dates are text, which the schema refuses
in one line where a number or a boolean stands (exit 2) before any run. The closed forms are the YAML 1.2.2
specification's core schema table (section 10.3.2)."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from tests.support.bad_input import refused
from tests.support.cli_run import make_project
from cosim.cli import main
from cosim.experiments import run as experiment_runs
from cosim.experiments.loader import bundled_scenarios
from cosim.formats.yaml_files import load_yaml_file

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

CORE = [  # (plain scalar, the value YAML 1.2 core gives it)
    ("017", 17), ("-0", 0), ("+3", 3), ("0o17", 15), ("0x1F", 31), ("5e-1", 0.5), ("1E3", 1000.0), (".5", 0.5),
    ("1.", 1.0), (".inf", math.inf), ("-.Inf", -math.inf), ("true", True), ("True", True), ("TRUE", True),
    ("false", False), ("~", None), ("null", None), ("NULL", None), ("", None),
]
TEXT_IN_1_2 = ["0b11110", "1_000.5", "1_0", "1:20", "yes", "no", "on", "off", "y", "2001-12-14", "0o8", "0xG"]


@pytest.mark.parametrize("text,value", CORE, ids=[c[0] or "empty" for c in CORE])
def test_core_scalars_have_their_1_2_values(tmp_path, text, value):
    path = tmp_path / "k.yaml"
    path.write_text(f"k: {text}\n")
    found = load_yaml_file(path)["k"]
    assert found == value and type(found) is type(value), (text, found)


@pytest.mark.parametrize("text", TEXT_IN_1_2)
def test_yaml_1_1_forms_are_text(tmp_path, text):
    """YAML 1.1 (PyYAML's SafeLoader) read these as 30, 1000.5, 10, 80, True, False, ... and a date."""
    path = tmp_path / "k.yaml"
    path.write_text(f"k: {text}\n")
    assert load_yaml_file(path)["k"] == text


def test_an_explicit_int_tag_on_a_1_1_form_is_refused_at_its_place(tmp_path):
    path = tmp_path / "k.yaml"
    path.write_text("k: !!int 0b11\n")
    with pytest.raises(ValueError, match="line 1, column 4: .*'0b11' is not a YAML 1.2 integer"):
        load_yaml_file(path)


def test_nan_is_a_float(tmp_path):
    (tmp_path / "k.yaml").write_text("k: .nan\n")
    assert math.isnan(load_yaml_file(tmp_path / "k.yaml")["k"])


class ReachedARun(BaseException):
    """A file with a YAML 1.1 number got past every check."""


@pytest.fixture
def no_runs(monkeypatch):
    def refuse(*args, **kwargs):
        raise ReachedARun("a YAML 1.1 number reached a run")

    for kind in list(experiment_runs.RUNNERS):
        monkeypatch.setitem(experiment_runs.RUNNERS, kind, refuse)
    monkeypatch.setattr("cosim.sweep.engine.run_sweep", refuse)
    monkeypatch.setattr("cosim.master.execution.simulate", refuse)


def _changed(source: Path, target: Path, old: str, new: str) -> Path:
    text = source.read_text()
    assert old in text, (source, old)
    target.write_text(text.replace(old, new, 1))
    return target


STEPS = bundled_scenarios()[0]
SCENARIO_CASES = [  # (old text, new text, key the message names): scenario keys and an `expect:` check
    ("stop_time: 5.0", "stop_time: 1_0", "simulation.stop_time"),
    ("stop_time: 5.0", "stop_time: 0b11110", "simulation.stop_time"),
    ("match_pd: true", "match_pd: yes", "match_pd"),
    ("tol: 2.0", "tol: 1:20", "tol"),
]


@pytest.mark.parametrize("old,new,key", SCENARIO_CASES, ids=[c[1] for c in SCENARIO_CASES])
def test_a_scenario_with_a_yaml_1_1_value_is_refused(no_runs, tmp_path, capsys, old, new, key):
    assert STEPS.name == "t1_t3_steps.yaml"
    target = _changed(STEPS, tmp_path / STEPS.name, old, new)
    refused(capsys, ["run", target, "--out", tmp_path / "out"], str(target), key, repr(new.split(": ")[1]))


def test_a_sweep_with_a_yaml_1_1_value_is_refused(no_runs, tmp_path, capsys):
    source = EXAMPLES / "t4_map_bandwidth_delay_fine.yaml"
    target = _changed(source, tmp_path / source.name, "stop_time: 5.0", "stop_time: 1:20")
    refused(capsys, ["sweep", target, "--out", tmp_path / "out", "--serial"], str(target), "simulation.stop_time",
            "'1:20'")


@pytest.fixture(scope="module")
def loop(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("loop") / "loop.ssp"
    assert main(["export-ssp", "--out", str(path), "--stop-time", "0.01"]) == 0
    return path


@pytest.mark.parametrize("value", ["1:20", "1_0"])
def test_a_signals_file_with_a_yaml_1_1_number_is_refused(no_runs, loop, tmp_path, capsys, value):
    signals = tmp_path / "s.yaml"
    signals.write_text(f"signals:\n  plant.tau_dist: {{kind: step, time: {value}, after: 1}}\n")
    refused(capsys, ["simulate", loop, "--signals", signals, "--out", tmp_path / "r.csv"], str(signals),
            "signals.plant.tau_dist.time", repr(value))


def test_a_system_file_with_a_yaml_1_1_number_is_refused(no_runs, controller_fmu, plant_fmu, tmp_path_factory,
                                                         capsys):
    project = make_project(tmp_path_factory.mktemp("project"), controller_fmu.path, plant_fmu.path)
    source = project / "examples" / "standard_loop.yaml"
    target = _changed(source, project / "examples" / "octal_loop.yaml", "stop_time: 2.0", "stop_time: 0b10")
    refused(capsys, ["simulate", target, "--out", project / "r.csv"], str(target), "stop_time", "'0b10'")
