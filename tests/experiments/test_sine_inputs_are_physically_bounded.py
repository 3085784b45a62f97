"""A prescribed sine (a hysteresis scenario's omega and amplitude, a frequency scenario's position input) is
bounded physically: omega in [1e-3, 1e6] rad/s (a period of 1.7 h down to 6.3 us), amplitude in (0, 1e3] rad.
omega 1e-300 (a period of 6e300 s) and amplitude 1e300 are one line naming the file and the key (exit 2 for
`check`), the limits themselves are read."""
import math
import subprocess
import sys

import pytest
import yaml

from cosim.errors import ScenarioError
from cosim.experiments.loader import bundled_scenarios, load_scenario

HYSTERESIS = {"name": "H", "kind": "hysteresis", "amplitude": 1.0, "omega": 2 * math.pi, "samples_per_period": 200,
              "settings": [{"name": "a", "k": 10.0, "beta": 0.5, "delta": 0.05, "nu": 0.05}]}


def frequency(change) -> dict:
    data = yaml.safe_load(next(p for p in bundled_scenarios() if "frequency" in p.name).read_text())
    change(data)
    return data


def write(tmp_path, data: dict):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("data,key,value", [
    ({**HYSTERESIS, "omega": 1e-300}, "omega", "1e-300"),
    ({**HYSTERESIS, "omega": 0.999e-3}, "omega", "0.000999"),
    ({**HYSTERESIS, "omega": 1.001e6}, "omega", "1001000"),
    ({**HYSTERESIS, "amplitude": 1e300}, "amplitude", "1e+300"),
    ({**HYSTERESIS, "amplitude": 1000.5}, "amplitude", "1000.5"),
    (frequency(lambda d: d["position_input"]["omegas"].update({"from": 1e-300})), "position_input.omegas.from",
     "1e-300"),
    (frequency(lambda d: d["position_input"]["omegas"].update({"to": 1e12})), "position_input.omegas.to", "1e+12"),
    (frequency(lambda d: d["position_input"].update(amplitude=1e300)), "position_input.amplitude", "1e+300"),
])
def test_a_sine_beyond_its_physical_range_is_one_line(tmp_path, data, key, value):
    path = write(tmp_path, data)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: {key}: ") and "\n" not in text, text
    assert float(text.rsplit("found ", 1)[1]) == float(value), text   # the value as given


@pytest.mark.parametrize("change", [dict(omega=1e-3), dict(omega=1e6), dict(amplitude=1e3), dict(amplitude=1e-6)])
def test_the_limits_themselves_are_read(tmp_path, change):
    assert load_scenario(write(tmp_path, {**HYSTERESIS, **change}))["kind"] == "hysteresis"


def test_check_refuses_a_period_of_6e300_seconds_with_exit_2(tmp_path):
    path = write(tmp_path, {**HYSTERESIS, "omega": 1e-300, "expect": [
        {"where": {"setting": "a"}, "metric": "dissipated_energy_J", "near": "predicted", "rtol": 0.05}]})
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "check", str(path), "--fmu-dir", str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and ": omega: " in run.stderr, run.stderr
