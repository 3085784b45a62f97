"""Sweep files: every key known (a typo gets a did-you-mean), values typed and in range, one line naming the file
and the key before any run; parameter generation against closed forms; expressions never reach eval."""
import math

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import DATA, load_scenario
from cosim.errors import ScenarioError
from cosim.sweep.expressions import ExpressionError, evaluate, parse_expression
from cosim.sweep.parameters import parameter_columns, samples

GOOD = {
    "name": "t", "kind": "sweep", "system": "standard_loop",
    "controllers": {"PHD": {"law": 1, "k": 81.81, "beta": 0.88}, "PD": {"law": 2, "k": 30.0, "b": 1.83}},
    "simulation": {"stop_time": 1.0, "step": 0.001},
    "parameters": {"grid": {"controller": ["PHD", "PD"], "plant.J": [0.1, 1.0]}},
    "metrics": ["stable", "overshoot_pct"],
}


def write(tmp_path, data) -> str:
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def edited(change) -> dict:
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    change(data)
    return data


@pytest.mark.parametrize("change,key,message", [
    (lambda d: d.update(paramters=d.pop("parameters")), "paramters", "did you mean 'parameters'"),
    (lambda d: d["simulation"].update(stop_tim=2.0), "simulation.stop_tim", "did you mean 'stop_time'"),
    (lambda d: d.update(metrics=["overshot_pct"]), "metrics[0]", "did you mean 'overshoot_pct'"),
    (lambda d: d["parameters"].update(gird={}), "parameters.gird", "did you mean 'grid'"),
    (lambda d: d["parameters"]["grid"].update({"plant.J": {"linspace": {"from": 0.1, "too": 2, "count": 3}}}),
     "parameters.grid.plant.J.linspace.too", "did you mean 'to'"),
    (lambda d: d["parameters"]["grid"].update({"plant.J": {"logspace": {"from": 0.0, "to": 2, "count": 3}}}),
     "parameters.grid.plant.J.logspace.from", "needs from and to > 0"),
    (lambda d: d["parameters"]["grid"].update({"plant.J": {"linspace": {"from": 0.1, "to": 2, "count": 2.5}}}),
     "parameters.grid.plant.J.linspace.count", "must be a finite integer"),
    (lambda d: d["parameters"]["grid"].update({"plant.J": ["heavy"]}), "parameters.grid.plant.J[0]",
     "must be a finite number, found 'heavy'"),
    (lambda d: d["parameters"]["grid"].update(controller=["PHD", "PID"]), "parameters.grid.controller",
     "'PID' is not a preset"),
    (lambda d: d["parameters"]["grid"].update(J=[1.0]), "parameters.grid.J", "not of the form component.variable"),
    (lambda d: d["parameters"].update(zip={"ctrl.k": [1, 2], "ctrl.b": [1, 2, 3]}), "parameters.zip",
     "one length"),
    (lambda d: d["parameters"].update(lhs={"count": 0, "ranges": {"ctrl.k": [1, 2]}}), "parameters.lhs.count",
     "must be >= 1"),
    (lambda d: d["parameters"].update(lhs={"count": 4, "ranges": {"ctrl.k": [2, 1]}}),
     "parameters.lhs.ranges.ctrl.k", "high must be above low"),
    (lambda d: d["parameters"].update(random={"count": 4, "ranges": {"plant.J": [0.1, 1]}}),
     "parameters.random.ranges.plant.J", "is varied twice"),
    (lambda d: d["simulation"].update(step=0.3), "simulation.step", "does not divide"),
    (lambda d: d["simulation"].update(step=-1), "simulation.step", "must be > 0"),
    (lambda d: d["simulation"].update(algorithm="euler"), "simulation.algorithm", "must be one of"),
    (lambda d: d.update(settle={"band": 0.05, "window": 5.0}), "settle.window", "must not exceed"),
    (lambda d: d.update(system="loop.ssp"), "system", "no such file"),
    (lambda d: d.update(system="loop.fmu"), "system", "must be 'standard_loop' or an .ssp file"),
    (lambda d: d.update(step={"target": math.inf}), "step.target", "must be a finite number"),
    (lambda d: d.update(expressions={"e": "__import__('os').system('true')"}), "expressions.e",
     "only the functions"),
    (lambda d: d.update(expressions={"stable": "max(plant.q)"}), "expressions.stable", "is a metric's name"),
    (lambda d: d.update(expressions={"2x": "max(plant.q)"}), "expressions.2x", "must be an identifier"),
    # a whole float (YAML 1.2 `1e9`) is its integer, so its bound speaks (it was "must be a finite integer")
    (lambda d: d["parameters"]["grid"].update({"plant.J": {"linspace": {"from": 0.1, "to": 2, "count": 1e9}}}),
     "parameters.grid.plant.J.linspace.count", "must be at most 10000000"),
    (lambda d: d["controllers"]["PD"].update(b="big"), "controllers.PD.b", "must be a finite number"),
    (lambda d: d.update(batch_size=0), "batch_size", "must be >= 1"),
    (lambda d: d.update(fmus="c"), "fmus", "must be auto (native C FMUs when gcc builds them), native or python"),
    (lambda d: d.pop("metrics"), "metrics", "needs the keys"),
    (lambda d: d.update(metrics=["stable", "overshoot_pct", "stable"]), "metrics[2]", "'stable' is listed twice"),
    # sizes bounded before anything is built (a linspace of 10^9 values once took 22 GB before the check)
    (lambda d: d["parameters"]["grid"].update({"plant.J": {"linspace": {"from": 0.1, "to": 2, "count": 10 ** 9}}}),
     "parameters.grid.plant.J.linspace.count", "must be at most 10000000"),
    (lambda d: d["parameters"].update(lhs={"count": 10 ** 10, "ranges": {"ctrl.k": [1, 2]}}),
     "parameters.lhs.count", "must be at most 10000000"),
    (lambda d: d["parameters"]["grid"].update({"ctrl.k": {"linspace": {"from": 1, "to": 2, "count": 5000}},
                                               "plant.J": {"logspace": {"from": 0.1, "to": 2, "count": 2000}}}),
     "parameters", "= 20000000 runs; at most 10000000"),
    (lambda d: d["simulation"].update(stop_time=1e12), "simulation.stop_time", "at most 1000000"),
])
def test_a_bad_sweep_file_is_refused_in_one_line_naming_the_file_and_key(tmp_path, change, key, message):
    path = write(tmp_path, edited(change))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    text = str(caught.value)
    assert text.startswith(path) and "\n" not in text, text
    assert message in text, text
    if "needs the keys" not in message:
        assert f": {key}: " in text, text


def test_a_good_sweep_file_and_the_bundled_maps_load(tmp_path):
    assert load_scenario(write(tmp_path, GOOD))["kind"] == "sweep"
    for name in ("t4_map_bandwidth_delay", "t4_map_inertia_delay"):
        assert load_scenario(DATA / f"{name}.yaml")["kind"] == "sweep"


def test_the_grid_is_the_full_product_first_parameter_slowest():
    columns = parameter_columns({"grid": {"controller": ["PHD", "PD"], "plant.J": [0.1, 0.2, 0.3]},
                                 "zip": {"ctrl.k": [1.0, 2.0], "ctrl.b": {"values": [3.0, 4.0], "scale": 10.0}}})
    assert columns["controller"].tolist() == ["PHD"] * 6 + ["PD"] * 6
    assert columns["plant.J"].tolist() == ([0.1] * 2 + [0.2] * 2 + [0.3] * 2) * 2
    assert columns["ctrl.k"].tolist() == [1.0, 2.0] * 6
    assert columns["ctrl.b"].tolist() == [30.0, 40.0] * 6  # zipped: k and b move together
    spaced = parameter_columns({"grid": {"a": {"logspace": {"from": 1.0, "to": 1000.0, "count": 4}},
                                         "b": {"linspace": {"from": 0.0, "to": 1.0, "count": 5}}}})
    assert np.allclose(np.unique(spaced["a"]), [1.0, 10.0, 100.0, 1000.0], rtol=1e-14)
    assert np.unique(spaced["b"]).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]


def test_latin_hypercube_puts_one_sample_in_every_stratum_and_repeats_with_its_seed():
    spec = {"method": "lhs", "count": 50, "seed": 7, "ranges": {"x": [2.0, 4.0], "y": {"from": 1.0, "to": 100.0,
                                                                                      "log": True}}}
    s = samples(spec)
    assert sorted(np.floor((s["x"] - 2.0) / 2.0 * 50).astype(int)) == list(range(50))
    assert sorted(np.floor(np.log10(s["y"]) / 2.0 * 50).astype(int)) == list(range(50))
    assert np.array_equal(samples(spec)["x"], s["x"])
    assert not np.array_equal(samples({**spec, "seed": 8})["x"], s["x"])
    uniform = samples({**spec, "method": "random", "count": 400})["x"]
    strata = np.bincount(np.floor((uniform - 2.0) / 2.0 * 400).astype(int), minlength=400)
    assert strata.max() > 1  # plain random sampling does not stratify: the check above can fail


def test_expressions_evaluate_like_numpy():
    record = np.zeros(4, dtype=[("time", float), ("plant.q", float), ("ctrl.tau", float)])
    record["time"], record["plant.q"], record["ctrl.tau"] = [0, 1, 2, 3], [0.0, 1.2, 0.9, 1.0], [5, -7, 1, 0]
    assert evaluate(parse_expression("max(abs(ctrl.tau)) / 7"), record) == 1.0
    # trapezoids: 2 * ((0 + 1.2) + (1.2 + 0.9) + (0.9 + 1.0)) / 2
    assert evaluate(parse_expression("integral(plant.q * 2)"), record) == pytest.approx(5.2, rel=1e-14)
    assert evaluate(parse_expression("final(plant.q) - initial(plant.q) + -(2 ** 3)"), record) == -7.0
    assert evaluate(parse_expression("integral(time)"), record) == 4.5
    with pytest.raises(ExpressionError, match="not recorded"):
        evaluate(parse_expression("max(plant.qd)"), record)
    with pytest.raises(ExpressionError, match="a series"):
        evaluate(parse_expression("abs(plant.q)"), record)


@pytest.mark.parametrize("text", ["__import__('os')", "plant.q.__class__.__mro__", "open('x')", "[1, 2]",
                                  "(lambda: 1)()", "plant.q if 1 else 2", "max(plant.q, key=1)", "os",
                                  "plant.q[0]", "'text'", "1 < 2", "globals()"])
def test_expressions_refuse_everything_but_arithmetic_on_recorded_variables(text):
    with pytest.raises(ExpressionError):
        parse_expression(text)


def test_the_largest_allowed_sweep_is_accepted_without_building_its_columns(tmp_path):
    """The bounds are inclusive, and checking a 10^7-run file builds nothing (the check stays fast and small)."""
    import tracemalloc

    from cosim.sweep.spec import MAX_RUNS, MAX_STEPS

    data = edited(lambda d: d["parameters"]["grid"].update(
        {"plant.J": {"linspace": {"from": 0.1, "to": 2, "count": MAX_RUNS // 2}}}))
    data["simulation"] = {"stop_time": MAX_STEPS * 0.001, "step": 0.001}
    data["settle"] = {"window": 1.0}
    tracemalloc.start()
    load_scenario(write(tmp_path, data))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20e6  # the columns would be 2 x 80 MB
