"""Signals files and scenario files: every wrong type, unknown key, bad table or size is refused in one line naming
the file and the key path (exit 2) before anything runs; files of the wrong type at every key never give a
traceback or exit 1."""
import copy
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.support.bad_input import refused
from cosim.cli import main
from cosim.experiments.report import report_markdown
from cosim.errors import ScenarioError
from cosim.experiments.loader import bundled_scenarios, load_scenario
from cosim.experiments.start_values import check_scenario_start_values
from cosim.formats.signals_file import read_signals_file
from cosim.formats.signals_file import SignalsFileError

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    path = tmp_path_factory.mktemp("signals") / "loop.ssp"
    assert main(["export-ssp", "--out", str(path), "--stop-time", "0.01"]) == 0
    return path


SIGNALS_CASES = [  # (file text, texts the message names)
    ("signals: [1, 2]", ["signals: must be a mapping", "[1, 2]"]),
    ("record: 5", ["record: must be a list"]),
    ("record: plant.q", ["record: must be a list", "'plant.q' (text)"]),
    ("record: [plant.q, 5]", ["record[1]: 5 is not a name"]),
    ("record: [plant.qq]", ["recorded variable plant.qq", "did you mean 'q'"]),
    ("signals:\n  plant.tau_dist: {kind: table}", ["signals.plant.tau_dist: a table needs times and values"]),
    ("signals:\n  plant.tau_dist: {kind: table, times: [0, 1], values: [1]}", ["times has 2 entries but values has 1"]),
    ("signals:\n  plant.tau_dist: {kind: table, times: [1, 0], values: [1, 2]}", ["times[1]: 0 is before 1"]),
    ("signals:\n  plant.tau_dist: {kind: step, time: abc, after: 1}", ["signals.plant.tau_dist.time", "'abc' (text)"]),
    ("signals:\n  plant.tau_dist: {kind: step, time: '5e-1', after: 1}", ["'5e-1' (text)"]),
    ("signals:\n  plant.tau_dist: {kind: step, tme: 0.5, after: 1}", ["tme: unknown key", "did you mean 'time'"]),
    ("signals:\n  plant.tau_dist: {kind: stp, time: 0.5}", ["'stp' (text) is not a signal kind", "'step'"]),
    ("signals:\n  plant.tau_dist: {kind: step, after: 1}", ["a step signal needs time"]),
    ("signals:\n  plant.tau_dist: {kind: chirp, amplitude: 1, omega0: 0, omega1: 4, duration: 1, sweep: exponential}",
     ["exponential chirp needs omega0 > 0"]),
    ("signals:\n  plant.tau_dist: {kind: chirp, amplitude: 1, omega0: 1, omega1: 4, duration: 0}",
     ["duration: must be > 0"]),
    ("signals:\n  plant.tau_dist: {kind: sine, amplitude: .nan, omega: 1}", ["amplitude: must be a finite number"]),
    ("signals:\n  plant.tau_dist: 5", ["signals.plant.tau_dist: must be a mapping with a kind"]),
    ("signals:\n  tau_dist: {kind: constant, value: 1}", ["'tau_dist' is not an input name"]),
    ("signals:\n  ctrl.q: {kind: constant, value: 1}", ["signal on ctrl.q", "connected to plant.q_meas"]),
    ("signals:\n  ctrl.law: {kind: constant, value: 1}", ["signal on ctrl.law", "an Integer parameter"]),
    ("signals:\n  plant.tau_dst: {kind: constant, value: 1}", ["no variable 'tau_dst'", "did you mean 'tau_dist'"]),
    ("sigals: {}", ["sigals: unknown key", "did you mean 'signals'"]),
    ("signals: {a: [}", ["line 1, column 15: not valid YAML"]),
    ("signals:\n  plant.tau_dist: {kind: table, csv: missing.csv}", ["missing.csv"]),
    ("signals:\n  plant.tau_dist: {kind: table, csv: empty.csv}", ["empty.csv: is empty"]),
    ("signals:\n  plant.tau_dist: {kind: table, csv: ragged.csv}", ["ragged.csv: line 3 has 1 fields, the header has 2"]),
    ("signals:\n  plant.tau_dist: {kind: table, csv: words.csv}", ["words.csv: line 2: 'abc' is not a finite number"]),
    ("signals:\n  plant.tau_dist: {kind: table, csv: ragged.csv, column: y}", ["has no column 'y'"]),
    ("signals:\n  plant.tau_dist: {kind: table, csv: header.csv}", ["header.csv: has a header but no rows"]),
]


@pytest.mark.parametrize("text,named", SIGNALS_CASES, ids=[c[1][0][:40] for c in SIGNALS_CASES])
def test_bad_signals_file_is_one_line_exit_2(loop, tmp_path, capsys, text, named):
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "ragged.csv").write_text("time,x\n0,1\n1\n")
    (tmp_path / "words.csv").write_text("time,x\n0,abc\n")
    (tmp_path / "header.csv").write_text("time,x\n")
    signals = tmp_path / "s.yaml"
    signals.write_text(text + "\n")
    refused(capsys, ["simulate", loop, "--step", "1e-3", "--signals", signals, "--out", tmp_path / "r.csv"],
            str(signals), *named)
    assert not (tmp_path / "r.csv").exists()


def test_yaml_1_2_numbers_are_numbers(loop, tmp_path):
    signals = tmp_path / "s.yaml"
    signals.write_text("signals:\n  plant.tau_dist: {kind: step, time: 5e-3, after: 1E1}\nrecord: [plant.tau_dist]\n")
    found, record = read_signals_file(signals)
    assert found["plant.tau_dist"].time == 0.005 and found["plant.tau_dist"].after == 10.0
    assert main(["simulate", str(loop), "--step", "1e-3", "--signals", str(signals), "--quiet", "--out",
                 str(tmp_path / "r.csv")]) == 0
    from cosim.formats.results import read_csv
    r = read_csv(tmp_path / "r.csv")  # row k holds the disturbance held over the step before it
    assert list(r["plant.tau_dist"][1:7]) == [0.0] * 5 + [10.0]


VALID_SIGNALS = {"signals": {"plant.tau_dist": {"kind": "chirp", "amplitude": 1.0, "omega0": 1.0, "omega1": 4.0,
                                                "duration": 1.0, "sweep": "linear"},
                             "ctrl.q_des": {"kind": "table", "times": [0.0, 0.005], "values": [0.0, 1.0],
                                            "interpolation": "linear"}},
                 "record": ["plant.q", "ctrl.tau"]}
junk = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(allow_nan=True), st.text(max_size=4),
                 st.lists(st.integers(0, 2), max_size=2), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


def _paths(data, prefix=()):
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _paths(value, prefix + (i,))


def _replace(data, path, value):
    data = copy.deepcopy(data)
    if not path:
        return value
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return data


SIGNAL_PATHS = list(_paths(VALID_SIGNALS))


@SETTINGS
@given(path=st.sampled_from(SIGNAL_PATHS), value=junk)
def test_signals_files_with_a_wrong_value_anywhere_never_give_a_traceback(loop, tmp_path, capsys, path, value):
    signals = tmp_path / "s.yaml"
    signals.write_text(yaml.safe_dump(_replace(VALID_SIGNALS, path, value)))
    code = main(["simulate", str(loop), "--step", "1e-3", "--signals", str(signals), "--quiet", "--out",
                 str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code in (0, 2), err
    assert err.count("\n") == (0 if code == 0 else 1) and "Traceback" not in err, err


# ---------------------------------------------------------------- scenario files

STEP = ("kind: step\nname: x\ninertias: [1.0]\ntarget: 1.0\nnominal_inertia: 1.0\n"
        "simulation: {step: 0.001, stop_time: 0.01}\n")
CASE = "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {match_pd: true}}]\n"
SCENARIO_CASES = [  # (file text, texts the message names)
    (STEP + CASE + "descripton: typo\n", ["descripton: unknown key", "did you mean 'description'"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {match_pdd: true}}]\n", ["cases[0].phd.match_pdd"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {match_pd: 'no'}}]\n",
     ["cases[0].phd.match_pd: must be true or false", "'no'"]),
    (STEP.replace("name: x", "name: 5") + CASE, ["name: must be non-empty text, found 5"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {match_pd: true}, printed: 5}]\n",
     ["cases[0].printed: must be a mapping"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {match_pd: true}, printed: {k: x}}]\n",
     ["cases[0].printed.k: must be a finite number"]),
    (STEP + "cases: [{name: 7, pd: {k: 1.0, b: 1.0}, phd: {match_pd: true}}]\n", ["cases[0]: must be a mapping"]),
    (STEP + CASE + "controller: {law: 2.5}\n", ["controller.law", "ctrl.law = 2.5", "whole number"]),
    (STEP + CASE + "plant: {seed: 1.5}\n", ["plant.seed", "plant.seed = 1.5"]),
    (STEP + CASE + "plant: {J0: 1.0}\n", ["plant.J0: the plant FMU has no variable 'J0'"]),
    (STEP + CASE + "controller: {q: 1.0}\n", ["controller.q: q is an input the closed loop connects"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0, law: 7}, phd: {match_pd: true}}]\n",
     ["cases[0].pd.law", "outside its declared range"]),
    (STEP.replace("stop_time: 0.01", "stop_time: 1e9") + CASE, ["simulation", "at most"]),
    (STEP.replace("step: 0.001", "stepp: 0.001") + CASE, ["simulation.stepp: unknown key", "did you mean 'step'"]),
    ("kind: frequency\nname: f\ncontroller: {k: 1.0, beta: 0.5}\ninertia: 1.0\nposition_input: {amplitude: 0.1, "
     "omegas: {from: 1.0, to: 2.0, count: 2e10}, samples_per_period: 8, periods: 1}\ntorque_input: {}\n",
     ["position_input.omegas.count"]),
    ("kind: hysteresis\nname: h\namplitude: 1.0\nomega: 1.0\nsamples_per_period: 8\nsettings: [{name: a, k: 1.0, "
     "betta: 0.5}]\n", ["settings[0].betta: the controller FMU has no variable 'betta'", "did you mean 'beta'"]),
    ("kind: step\nname: [x\n", ["line 3, column 1: not valid YAML"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {k: 10.0, beta: 1.0}}]\n",
     ["cases[0].phd: ctrl: parameter beta = 1.0 is outside the allowed range 0 <= beta < 1"]),
    (STEP + "cases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {k: 10.0, beta: 0.5, delta: 0}}]\n",
     ["cases[0].phd: ctrl: parameter delta = 0.0 is not allowed with law = 1"]),
    (STEP + CASE + "plant: {J: 0.5}\n", ["plant.J: the scenario sets J itself (from inertias)"]),
]


@pytest.mark.parametrize("text,named", SCENARIO_CASES, ids=[c[1][0][:40] for c in SCENARIO_CASES])
def test_bad_scenario_file_is_one_line_exit_2(tmp_path, capsys, text, named):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    refused(capsys, ["run", path, "--out", tmp_path / "out"], str(path), *named)
    assert not (tmp_path / "out" / "results.json").exists()


@SETTINGS
@given(index=st.integers(0, len(bundled_scenarios()) - 1), data=st.data(), value=junk)
def test_scenarios_with_a_wrong_value_anywhere_are_refused_in_one_line(controller_fmu, plant_fmu, tmp_path, index,
                                                                       data, value):
    """Loading and the start-value checks (model description, dry initialization) raise nothing but ScenarioError."""
    fmus = {"controller": controller_fmu.path, "plant": plant_fmu.path}
    source = bundled_scenarios()[index]
    document = yaml.safe_load(source.read_text())
    path = data.draw(st.sampled_from([p for p in _paths(document) if p and p != ("kind",)]))
    broken = _replace(document, path, value)
    target = tmp_path / "scenario.yaml"
    target.write_text(yaml.safe_dump(broken))
    try:
        check_scenario_start_values(load_scenario(target), fmus)
    except ScenarioError as error:
        assert "\n" not in str(error) and str(target) in str(error), str(error)


def test_report_says_no_overshoot_and_describes_the_scenario_it_ran():
    rows = [{"case": "X", "controller": c, "inertia": 1.0, "overshoot_pct": o, "peak_time_s": 6.184,
             "predicted_overshoot_pct": None} for c, o in (("PHD", 12.5), ("PD", -0.0001))]
    gains = [{"case": "X", "k_phd": 1.0, "beta": 0.5, "printed_k_phd": None, "printed_beta": None, "pd_k": 1.0,
              "pd_b": 1.0}]
    text = report_markdown({"step": rows, "gains": gains}, [],
                           [{"name": "mine", "description": "my step", "source": "mine.yaml"}])
    assert "| X | PD | 1 | n/a | no overshoot | n/a (no overshoot) |" in text and "-0.00" not in text
    assert "| X | PHD | 1 | n/a | 12.50 | 6.184 |" in text
    assert text.startswith("# phd-cosim: mine") and "mine.yaml" in text and "paper" not in text
    assert "T.3" not in text and "T.4" not in text
    paper = report_markdown({"step": rows, "gains": gains}, [])
    assert paper.startswith("# phd-cosim: the paper's experiments")
