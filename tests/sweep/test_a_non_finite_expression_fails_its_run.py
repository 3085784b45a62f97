"""An expression whose value on a run is NaN or infinite (sqrt of a negative number, a division by zero) fails
that run's row: status 'failed', the value NaN (as a failed run's metrics are), the error naming the expression;
the run's other metrics are kept. A finite expression on the same run leaves it ok. (A constant part that is not
finite is refused when the file is read: tests/sweep/test_sweep_values_are_checked_before_any_run.py.)"""
import math

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import load_scenario
from cosim.sweep.engine import run_sweep
from cosim.sweep.store import read_results

BASE = {
    "name": "nonfinite", "kind": "sweep", "system": "standard_loop",
    "controllers": {"PHD": {"law": 1, "k": 81.81, "beta": 0.88, "delta": 0.05, "nu": 0.05}},
    "start_values": {"ctrl": {"wc": 120.0}, "plant": {"J": 0.187}},
    "simulation": {"stop_time": 0.05, "step": 0.001},
    "settle": {"band": 0.05, "window": 0.01},
    "parameters": {"grid": {"controller": ["PHD"], "plant.sea_wn": [60.0, 180.0]}},
    "metrics": ["final_error"],
}


@pytest.fixture(scope="module")
def loop(controller_native_fmu, plant_native_fmu) -> dict:
    return {"controller": str(controller_native_fmu.path), "plant": str(plant_native_fmu.path)}


def sweep(folder, loop: dict, expressions: dict) -> dict:
    folder.mkdir()
    path = folder / "s.yaml"
    path.write_text(yaml.safe_dump({**BASE, "expressions": expressions}))
    run_sweep(load_scenario(path), folder / "out", serial=True, progress=False, fmus=loop)
    return read_results(folder / "out")


@pytest.mark.parametrize("text,shown", [
    ("sqrt(min(plant.q) - 10)", "nan"),            # q starts at 0 and stays below 10 rad: sqrt of a negative
    ("1 / (final(plant.q) * 0)", "inf"),           # x / 0 with x > 0 (the step toward target 1 has started)
])
def test_a_non_finite_expression_fails_its_run_and_a_finite_one_does_not(tmp_path, loop, text, shown):
    bad = sweep(tmp_path / "bad", loop, {"x": text})
    assert bad["status"].tolist() == ["failed", "failed"]
    assert all(np.isnan(bad["x"]))
    assert all(f"expression x = {shown}" in e and text in e for e in bad["error"]), bad["error"]
    good = sweep(tmp_path / "good", loop, {"x": "sqrt(10 - min(plant.q))"})
    assert good["status"].tolist() == ["ok", "ok"] and all(np.isfinite(good["x"]) & (good["x"] >= math.sqrt(10)))
    assert np.array_equal(bad["final_error"], good["final_error"]) and all(np.isfinite(good["final_error"]))


def test_which_values_of_a_row_are_not_numbers():
    """An infinite metric (a diverged run's energy) fails the row; a step metric's NaN says it does not exist
    (no settling) and is kept; NaN in a metric every run has (energy, torque, final error, stable) is not."""
    from cosim.sweep.runner import not_finite

    row = {"settling_time_s": math.nan, "overshoot_pct": 12.5, "energy_J": math.inf, "final_error": math.nan,
           "max_abs_torque": 3.0, "x": -math.inf}
    found = not_finite(row, ["settling_time_s", "overshoot_pct", "energy_J", "final_error", "max_abs_torque"],
                       {"x": "1 / (final(plant.q) * 0)"})
    assert found == ["metric energy_J = inf, not a finite number (the run diverged?)",
                     "metric final_error = nan, not a finite number (the run diverged?)",
                     "expression x = -inf (1 / (final(plant.q) * 0)), not a finite number"]
    assert math.isnan(row["energy_J"]) and math.isnan(row["x"]) and row["overshoot_pct"] == 12.5
    finite = {"settling_time_s": math.nan, "energy_J": 4.0}
    assert not_finite(finite, ["settling_time_s", "energy_J"], {}) == [] and finite["energy_J"] == 4.0
