"""Figure wording: Fig. 1's loops are closed curves, Fig. 2's scaled curve names its scale, Fig. 5 says 'no
overshoot' rather than '-0.0 %'."""
import math

import numpy as np
import pytest

from cosim.experiments import figures


@pytest.fixture
def captured(monkeypatch):
    saved = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: saved.append(fig) or path)
    return saved


def loops(n: int = 200):
    t = np.arange(n) / n  # one period sampled one step short of t = T, as the scenario records it
    dq, tau = -np.cos(2 * math.pi * t), 10.0 * np.sin(2 * math.pi * t) - 3.0 * np.cos(2 * math.pi * t)
    phase = np.where(dq * np.sin(2 * math.pi * t) > 0, "reactive", "proactive")
    loop = {"name": "(a) reference", "t": t, "dq": dq, "tau": tau, "phase": phase}
    row = {"name": "(a) reference", "beta": 0.5, "delta": 0.05, "nu": 0.05, "dissipated_energy_J": 1.0}
    return {"kind": "hysteresis", "scenario": "h", "loops": [loop] * 4, "hysteresis": [row] * 4}


def test_fig1_loops_are_closed(captured, tmp_path):
    figures.hysteresis_loops(loops(), tmp_path / "f.png")
    for ax in captured[0].axes:
        x, y = ax.lines[0].get_xdata(), ax.lines[0].get_ydata()
        assert (x[0], y[0]) == (x[-1], y[-1]) and x[0] == -1.0  # the gap at dq = -1 is closed


def test_fig2_scaled_curve_names_its_scale(captured, tmp_path):
    result = loops()
    figures.phases(result, tmp_path / "f.png")
    right = captured[0].axes[1]
    label = right.get_legend().get_texts()[1].get_text()
    scale = np.max(np.abs(result["loops"][0]["tau"])) / np.max(np.abs(result["loops"][0]["dq"]))
    assert f"dq x {scale:.3g} N.m/rad" in label
    assert np.allclose(right.lines[1].get_ydata(), result["loops"][0]["dq"] * scale)


@pytest.mark.parametrize("overshoot,text", [(-1e-6, "no overshoot"), (0.0, "no overshoot"), (12.34, "12.3 %")])
def test_overshoot_text(overshoot, text):
    assert figures.overshoot_text(overshoot) == text
