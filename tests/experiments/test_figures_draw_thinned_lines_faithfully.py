"""Figures draw long traces thinned (cosim.experiments.figures.drawable) to what a panel can show: at most ~2000 points,
in time order, with every bucket's extremes, so the overshoot peak, its time and the final value are drawn
exactly; short traces are drawn whole."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.experiments import figures
from cosim.experiments.figures import MAX_LINE_POINTS, drawable


@pytest.mark.parametrize("n", [25_001, 5_001, 2_001, 100_003])
def test_thinning_keeps_the_extremes_and_the_ends(n):
    t = np.arange(n) * 2e-4
    q = 1.0 - np.exp(-3 * t) * np.cos(40 * t) + 1e-3 * np.sin(997 * t)
    x, y = drawable(t, q)
    assert len(x) <= MAX_LINE_POINTS + 2 and np.all(np.diff(x) > 0)
    assert (x[0], y[0], x[-1], y[-1]) == (t[0], q[0], t[-1], q[-1])
    assert y.max() == q.max() and x[np.argmax(y)] == t[np.argmax(q)] and y.min() == q.min()
    assert set(zip(x.tolist(), y.tolist())) <= set(zip(t.tolist(), q.tolist()))  # only samples, none made up


def test_short_traces_are_drawn_whole():
    t = np.arange(MAX_LINE_POINTS) * 1e-3
    x, y = drawable(t, np.sin(t))
    assert x is t or np.array_equal(x, t)
    assert len(y) == MAX_LINE_POINTS


def test_fig5_draws_each_traces_peak(monkeypatch, tmp_path):
    saved = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: saved.append(fig) or path)
    t = np.arange(25_001) * 2e-4
    traces, rows = [], []
    for inertia, controller in ((15.0, "PHD"), (50.0, "PD")):
        q = 1.0 - np.exp(-t / inertia * 10) * np.cos(20 * t)
        traces.append({"case": "T.1", "controller": controller, "inertia": inertia, "time": t, "q": q})
        rows.append({"case": "T.1", "controller": controller, "inertia": inertia,
                     "overshoot_pct": 100 * (q.max() - 1.0)})
    figures.step_grid({"traces": traces, "step": rows}, tmp_path / "f.png")
    lines = [line for ax in saved[0].axes for line in ax.lines]
    assert len(lines) == 2
    for line, trace in zip(lines, traces):
        assert len(line.get_xdata()) < 2100 and np.max(line.get_ydata()) == trace["q"].max()
