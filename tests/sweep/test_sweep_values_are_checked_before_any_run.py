"""Every value a sweep sets (grid and zip columns, sampled ranges' bounds, presets, start values, the step input)
is checked against the FMUs' model descriptions and a dry initialization before any run: one line naming the
file, the exact key, the value and what is allowed, and nothing created under the output folder. Expressions
whose kind or constant parts are wrong are refused up front; NaN answers come without numpy warnings."""
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.errors import ScenarioError
from cosim.experiments.loader import load_scenario
from cosim.sweep.engine import run_sweep
from cosim.sweep.expressions import ExpressionError, evaluate, parse_expression
from cosim.sweep.plan import make_plan
from cosim.sweep.store import read_results

ROOT = Path(__file__).resolve().parents[2]

BASE = {
    "name": "values", "kind": "sweep", "system": "standard_loop",
    "controllers": {"PHD": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05},
                    "PD": {"law": 2, "k": 30.0, "b": 1.83}},
    "start_values": {"ctrl": {"wc": 120.0}, "plant": {"J": 0.187}},
    "simulation": {"stop_time": 0.05, "step": 0.001},
    "settle": {"band": 0.05, "window": 0.01},
    "parameters": {"grid": {"controller": ["PHD", "PD"], "plant.sea_delay": [0.0, 0.001]}},
    "metrics": ["stable", "overshoot_pct"],
    "expressions": {"peak_power": "max(abs(plant.tau_act * plant.qd))"},
    "figure": {"x": {"parameter": "plant.sea_wn"}, "y": {"parameter": "plant.sea_delay"}},
}
BASE["parameters"]["grid"]["plant.sea_wn"] = [60.0, 180.0]


@pytest.fixture(scope="module")
def loop(controller_native_fmu, plant_native_fmu) -> dict:
    return {"controller": str(controller_native_fmu.path), "plant": str(plant_native_fmu.path)}


def sweep_file(tmp_path: Path, change) -> str:
    data = yaml.safe_load(yaml.safe_dump(BASE))
    change(data)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def grid(**values):
    return lambda d: d["parameters"]["grid"].update({k.replace("__", "."): v for k, v in values.items()})


def refusal(tmp_path: Path, loop: dict, change) -> str:
    """The one-line refusal of the changed file; nothing may appear under the output folder."""
    path = sweep_file(tmp_path, change)
    with pytest.raises(ValueError) as caught:
        make_plan(load_scenario(path), tmp_path / "out" / "fmu", fmus=loop)
    text = str(caught.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, text
    assert not (tmp_path / "out").exists()
    return text[len(path) + 2:]


@pytest.mark.parametrize("change,expected", [
    (grid(ctrl__law=[1, 2.5]), "parameters.grid.ctrl.law: ctrl.law = 2.5 is not allowed; it is an Integer and "
                               "needs a whole number"),
    (grid(ctrl__law=[1, 4]), "parameters.grid.ctrl.law: ctrl.law = 4 is outside its declared range 1 .. 3"),
    (lambda d: d["controllers"]["PD"].update(law=7),
     "controllers.PD.law: ctrl.law = 7 is outside its declared range 1 .. 3"),
    (lambda d: d["start_values"]["plant"].update(J=-1.0),
     "start_values.plant.J: plant.J = -1.0 is outside its declared range >= 0"),
    (grid(ctrl__beta=[0.5, 1.5]), "parameters.grid.ctrl.beta: ctrl.beta = 1.5 is outside its declared range 0 .. 1"),
    (lambda d: d["parameters"].update(zip={"ctrl.beta": [0.5, -0.1], "ctrl.k": [1.0, 2.0]}),
     "parameters.zip.ctrl.beta: ctrl.beta = -0.1 is outside its declared range 0 .. 1"),
    (lambda d: d["parameters"].update(lhs={"count": 3, "ranges": {"ctrl.beta": [0.5, 1.5]}}),
     "parameters.lhs.ranges.ctrl.beta: ctrl.beta = 1.5 is outside its declared range 0 .. 1"),
    (lambda d: d["parameters"].update(random={"count": 3, "ranges": {"ctrl.law": [1, 3]}}),
     "parameters.random.ranges.ctrl.law: ctrl.law is an Integer; sampled values are not whole"),
    (grid(ctrl__tau=[0.5]), "parameters.grid.ctrl.tau: ctrl.tau is an output; only parameters and inputs"),
    (grid(ctrl__q_des=[0.5]), "parameters.grid.ctrl.q_des: ctrl.q_des is the step input (step.input)"),
    (grid(ctrl__qd=[0.5]), "parameters.grid.ctrl.qd: ctrl.qd is an input connected to plant."),
    (lambda d: d["start_values"]["ctrl"].update(q=0.1), "start_values.ctrl.q: ctrl.q is an input connected to "),
    (lambda d: d.update(step={"input": "ctrl.tau"}), "step.input: ctrl.tau is a Real output; the step drives"),
    (grid(step__time=[0.01, 0.05]), "parameters.grid.step.time: step.time = 0.05 s is not allowed; the step must "
                                    "come at 0 <= t < simulation.stop_time = 0.05 s"),
    (lambda d: d["parameters"].update(lhs={"count": 2, "ranges": {"step.time": [-0.01, 0.01]}}),
     "parameters.lhs.ranges.step.time: step.time = -0.01 s is not allowed"),
    (lambda d: d["controllers"]["PHD"].update(delta=0.0), "controllers.PHD: ctrl refuses these values at "
                                                          "initialization"),
])
def test_a_value_its_variable_cannot_take_is_refused_before_any_run(tmp_path, loop, change, expected):
    assert refusal(tmp_path, loop, change).startswith(expected)


@pytest.mark.parametrize("change,expected", [
    (lambda d: d["expressions"].update(peak_power="max(abs(plant.tau_ac))"),
     "expressions.peak_power: plant has no variable 'tau_ac'; did you mean 'tau_act'"),
    (lambda d: d.update(observe={"torque": "ctrl.taux"}), "observe.torque: ctrl has no variable 'taux'"),
    (lambda d: d.update(step={"input": "ctrl.q_dse"}), "step.input: ctrl has no variable 'q_dse'; did you mean"),
    (lambda d: d["controllers"]["PD"].update(lw=2), "controllers.PD.lw: ctrl has no variable 'lw'; did you mean "
                                                    "'law'"),
    (lambda d: d["start_values"].update(plnt={"J": 1.0}), "start_values.plnt: no component 'plnt'"),
    (lambda d: d["start_values"]["plant"].update(Jj=1.0), "start_values.plant.Jj: plant has no variable 'Jj'"),
    (lambda d: d["parameters"].update(lhs={"count": 2, "ranges": {"ctrl.bta": [0.1, 0.2]}}),
     "parameters.lhs.ranges.ctrl.bta: ctrl has no variable 'bta'; did you mean 'beta'"),
    (grid(step__targt=[1.0]), "parameters.grid.step.targt: no component 'step'"),
    (lambda d: d["parameters"]["grid"].update({"plant.sea_dealy": d["parameters"]["grid"].pop("plant.sea_delay")}),
     "parameters.grid.plant.sea_dealy: plant has no variable 'sea_dealy'; did you mean 'sea_delay'"),
    (lambda d: d["figure"]["y"].update(parameter="plant.sea_wn"), "figure.y.parameter: must differ from figure.x"),
    (lambda d: d["figure"]["y"].update(parameter="plant.J"), "figure.y.parameter: must be a numeric grid parameter"),
    # a third varied parameter would put several runs in one cell of the map, the last drawn hiding the others
    (grid(ctrl__beta=[0.5, 0.9]), "figure: a map is drawn over figure.x and figure.y only, one run per cell and "
                                  "controller, but the sweep also varies 'ctrl.beta'"),
    (lambda d: d["parameters"].update(zip={"plant.J": [0.1, 0.2], "ctrl.nu": [0.05, 0.1]}),
     "figure: a map is drawn over figure.x and figure.y only, one run per cell and controller, but the sweep also "
     "varies 'ctrl.nu', 'plant.J'"),
])
def test_a_name_the_fmus_do_not_have_is_blamed_on_its_exact_key(tmp_path, loop, change, expected):
    assert refusal(tmp_path, loop, change).startswith(expected)


def test_a_figure_beside_a_parameter_with_one_value_is_drawn(tmp_path, loop):
    plan, _, columns = make_plan(load_scenario(sweep_file(tmp_path, grid(ctrl__beta=[0.9]))), tmp_path / "out" / "fmu",
                                 fmus=loop)
    assert len(columns["ctrl.beta"]) == 8 and set(columns["ctrl.beta"]) == {0.9}


def test_a_good_file_moves_its_fmus_into_the_output_folder_only_when_known_good(tmp_path, loop):
    plan, files, columns = make_plan(load_scenario(sweep_file(tmp_path, lambda d: None)), tmp_path / "out" / "fmu",
                                     fmus=loop)
    assert sorted(files.values()) == sorted(loop.values())  # given FMUs are used where they are
    assert len(columns["controller"]) == 8


def test_a_value_only_the_fmu_refuses_at_initialization_stays_a_failed_row(tmp_path, loop):
    """delta = 0 is inside the declared range (min 0) but law 1 needs delta > 0: the FMU says so at
    initialization; a swept value is a row's business, not a refusal of the file."""
    path = sweep_file(tmp_path, lambda d: d["parameters"].update(
        grid={"controller": ["PHD"], "ctrl.delta": [0.0, 0.05]}) or d.pop("figure"))
    summary = run_sweep(load_scenario(path), tmp_path / "out", serial=True, progress=False, fmus=loop)
    table = read_results(tmp_path / "out")
    assert summary["failed"] == 1 and table["status"].tolist() == ["failed", "ok"]
    assert "delta" in table["error"][0], table["error"][0]


def test_the_bundled_maps_pass_the_value_checks(tmp_path, loop):
    from cosim.experiments.loader import DATA

    for name in ("t4_map_bandwidth_delay", "t4_map_inertia_delay"):
        make_plan(load_scenario(DATA / f"{name}.yaml"), tmp_path / name, fmus=loop)


@pytest.mark.parametrize("text,message", [
    ("abs(plant.q)", "gives a series, not a number"),
    ("plant.q - final(plant.q)", "gives a series, not a number"),
    ("time", "gives a series, not a number"),
    ("1/0", "1 / 0 cannot be computed"),
    ("max(plant.q) * 10 ** 10 ** 10", "10 ** 10 ** 10 cannot be computed"),
    ("max(plant.q) + (-8) ** 0.5", "not a real number"),
    ("max(plant.q) + max", "max is a function"),
    ("exp(exp(exp(1e2)))", "it is inf, not a finite number"),      # overflow by numpy: inf, not an error
    ("max(plant.q) + log(-1)", "log(-1) cannot be computed: it is nan"),
    ("max(plant.q) * -exp(1e3)", "-exp(1000.0) cannot be computed: it is -inf"),
])
def test_an_expression_that_cannot_give_a_number_is_refused_when_parsed(text, message):
    with pytest.raises(ExpressionError) as caught:
        parse_expression(text)
    assert message in str(caught.value), caught.value


def test_an_expression_error_is_a_one_line_refusal_of_the_file(tmp_path):
    path = sweep_file(tmp_path, lambda d: d["expressions"].update(peak_power="1/0"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert str(caught.value).startswith(f"{path}: expressions.peak_power: '1/0': 1 / 0 cannot be computed")


def test_nan_answers_come_without_numpy_warnings():
    record = np.zeros(3, dtype=[("time", float), ("plant.q", float)])
    record["time"] = [0.0, 1.0, 2.0]
    record["plant.q"] = [1e200, -1.0, 0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isnan(evaluate(parse_expression("log(min(plant.q))"), record))
        assert np.isnan(evaluate(parse_expression("max(log(plant.q))"), record))  # log(-1) in a series
        assert evaluate(parse_expression("max(plant.q * plant.q)"), record) == np.inf  # overflow
        assert evaluate(parse_expression("integral(1)"), record) == 2.0
        assert evaluate(parse_expression("mean(sqrt(plant.q * 0 + 4))"), record) == 2.0


def test_a_refused_ssp_sweep_creates_nothing_in_its_output_folder(tmp_path, status_fmu):
    """The FMUs of an SSP are extracted to a temporary folder first: a file refused after extraction (an
    expression naming a variable the FMU lacks) leaves --out absent, exit 2, the exact key in the message."""
    from cosim.formats.ssp import write_ssp
    from cosim.master.system import Component, System

    write_ssp(System(components=(Component("s", status_fmu.path, {"fail_at": 1000000, "status_at_fail": 3}),)),
              tmp_path / "tiny.ssp", name="tiny", stop_time=0.005)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump({
        "name": "tiny", "kind": "sweep", "system": "tiny.ssp", "step": {"input": "s.u"},
        "observe": {"response": "s.y"}, "simulation": {"stop_time": 0.005, "step": 0.001},
        "parameters": {"grid": {"s.fail_at": [1000, 2000]}}, "metrics": ["final_error"],
        "expressions": {"y_final": "final(s.yy)"}}))
    out = tmp_path / "out" / "deeper"
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(out), "--serial"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip() == (f"phd-cosim sweep: {path}: expressions.y_final: s has no variable 'yy'; "
                                  "did you mean 'y'?"), run.stderr
    assert not (tmp_path / "out").exists()
    path.write_text(path.read_text().replace("final(s.yy)", "final(s.y)"))
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(out), "--serial",
                          "--quiet"], capture_output=True, text=True, cwd=tmp_path, timeout=120,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert run.returncode == 0 and run.stderr == "", run.stderr
    assert [p.suffix for p in (out / "fmu").rglob("*.fmu")] == [".fmu"]  # moved in once the file was good
    assert read_results(out)["y_final"].tolist() == [1.0, 1.0]


def test_a_run_table_beyond_the_bound_is_refused_before_any_run(tmp_path, loop, monkeypatch):
    """50 steps: 51 rows x (columns + 1) x 8 bytes >= 816 bytes, over a bound of 100 bytes (0.0001 MB); the same file
    plans under the default bound (4 GB)."""
    from cosim.master.table_bound import VARIABLE

    monkeypatch.setenv(VARIABLE, "0.0001")
    text = refusal(tmp_path, loop, lambda d: None)
    assert text.startswith("each run: 50 macro steps recorded every step is 51 rows x "), text
    assert "at most 0.0001 MB" in text and VARIABLE in text, text
    monkeypatch.delenv(VARIABLE)
    make_plan(load_scenario(sweep_file(tmp_path, lambda d: None)), tmp_path / "ok" / "fmu", fmus=loop)
