"""Scenario files are data: the bundled ones load, bad ones are refused by file and key; the stability search
brackets a known boundary."""
import pytest

from cosim.errors import ScenarioError
from cosim.experiments.loader import bundled_scenarios, load_scenario
from cosim.experiments.stability import bisect


def test_bundled_scenarios_load():
    kinds = [load_scenario(p)["kind"] for p in bundled_scenarios()]
    assert kinds == ["step", "step", "stability", "frequency", "hysteresis", "sweep", "sweep"]


@pytest.mark.parametrize("text,message", [
    ("kind: spin\nname: x\n", "kind = 'spin' is not known"),
    ("kind: step\nname: x\n", "a step scenario needs the keys"),
    ("- just a list\n", "a scenario is a mapping"),
    ("kind: [unclosed\n", "not valid YAML"),
])
def test_bad_scenario_files_are_refused_by_name(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=message) as caught:
        load_scenario(path)
    assert str(path) in str(caught.value) and "\n" not in str(caught.value)


def test_bisection_brackets_the_boundary():
    calls = []

    def ok(x):
        calls.append(x)
        return x >= 3.7

    found = bisect(ok, 1.0, 10.0, iterations=12, stable_above=True)
    assert found["bracket"][0] < 3.7 <= found["bracket"][1] == found["boundary"]
    assert found["bracket"][1] - found["bracket"][0] == pytest.approx(9.0 / 2 ** 12)
    below = bisect(lambda x: x <= 0.0123, 0.0, 0.06, iterations=12, stable_above=False)
    assert below["bracket"][0] == below["boundary"] <= 0.0123 < below["bracket"][1]
    assert bisect(lambda x: False, 0.0, 1.0, 5, True)["boundary"] is None
