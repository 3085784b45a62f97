"""Whole closed loops through the master give the same numbers, bit for bit, with the native twins as with the
pythonfmu FMUs: T.1 at its three inertias (ideal actuator) and T.4 on the hardware-like plant (actuator loop,
delay, velocity low-pass, quantizing noisy encoder)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import bundled_scenarios
from cosim.experiments.run import run_scenario


def first_case_of(name: str, folder) -> str:
    """A copy of the bundled scenario file `name` with only its first case (T.1 of T.1-T.3)."""
    source = next(p for p in bundled_scenarios() if p.name == name)
    data = yaml.safe_load(source.read_text())
    data["cases"] = data["cases"][:1]
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


def differences(a, b, where="") -> list[str]:
    """Every place where two results differ in any bit (arrays and floats compared by their bit patterns)."""
    if isinstance(a, dict):
        if set(a) != set(b):
            return [f"{where}: keys {sorted(a)} != {sorted(b)}"]
        return [d for k in a for d in differences(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, (list, tuple)):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{i}]")]
    if isinstance(a, np.ndarray):
        if a.dtype.names:
            return [d for n in a.dtype.names for d in differences(a[n], b[n], f"{where}.{n}")]
        same = a.shape == b.shape and a.tobytes() == b.tobytes()
        return [] if same else [f"{where}: arrays differ"]
    if isinstance(a, float):
        return [] if (a == b and math.copysign(1, a) == math.copysign(1, b)) or (a != a and b != b) else \
            [f"{where}: {a!r} != {b!r}"]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["t1_t3_steps.yaml", "t4_hardware_steps.yaml"])
def test_scenario_results_are_identical_with_native_fmus(tmp_path, controller_fmu, plant_fmu,
                                                         controller_native_fmu, plant_native_fmu, name):
    path = first_case_of(name, tmp_path)
    python = run_scenario(path, {"controller": str(controller_fmu.path), "plant": str(plant_fmu.path)})
    native = run_scenario(path, {"controller": str(controller_native_fmu.path), "plant": str(plant_native_fmu.path)})
    assert len(python["traces"]) == 2 * len(yaml.safe_load(path.read_text())["inertias"])
    assert differences(native, python) == []


def test_the_comparison_sees_one_bit():
    a = {"x": np.array([1.0, 2.0]), "y": [0.5]}
    b = {"x": np.array([1.0, np.nextafter(2.0, 3.0)]), "y": [0.5]}
    assert differences(a, b) == [".x: arrays differ"]
    assert differences({"z": 0.0}, {"z": -0.0}) == [".z: 0.0 != -0.0"]
