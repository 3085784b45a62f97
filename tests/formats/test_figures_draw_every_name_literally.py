"""Figures draw names from scenario and sweep files literally: mathtext (`$...$`, malformed or not) is never parsed,
so it cannot raise; a legend entry that starts with `_` stays in the legend; control characters are escaped.
Two scenarios whose figures would share a file name are refused in one line before any run (`T.1` and `T 1`)."""
import numpy as np
import pytest
import yaml

from cosim.experiments import figures
from cosim.experiments.design_maps import design_map
from cosim.experiments.figures import check_distinct_figures, figure_key
from cosim.platform.text_forms import plot_text
from tests.support.cli_run import cli

HOSTILE = ["$\\frac{$", "$x$", "_hidden", "a\nb", "esc\x1b[31m", "dollar \\$ sign", "$$", "\\", "é漢"]


def test_contrast_matplotlib_parses_dollars_and_drops_underscore_labels(tmp_path):
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    ax.plot([0, 1], label="_hidden")
    assert ax.legend().get_texts() == []
    ax.set_title("$\\frac{$")
    with pytest.raises(ValueError):
        ax.figure.savefig(tmp_path / "x.png")


@pytest.mark.parametrize("name", HOSTILE)
def test_plot_text_is_drawn_as_written(tmp_path, name):
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    ax.plot([0, 1], label=plot_text(name))
    ax.set_title(plot_text(name))
    ax.figure.savefig(tmp_path / "x.png")
    [entry] = ax.get_legend_handles_labels()[1]
    assert entry.lstrip("\u200b").replace("\\$", "$") == name.translate({10: "\\n", 27: "\\x1b"})


def test_step_grid_with_hostile_case_names_saves(tmp_path):
    t = np.linspace(0, 1, 50)
    traces, rows = [], []
    for case in HOSTILE[:4]:
        for controller in ("PHD", "PD"):
            traces.append({"case": case, "controller": controller, "inertia": 1.0, "time": t, "q": 1 - np.cos(t)})
            rows.append({"case": case, "controller": controller, "inertia": 1.0, "overshoot_pct": 3.0})
    path = figures.step_grid({"traces": traces, "step": rows}, tmp_path / "f.png")
    assert path.stat().st_size > 0


def test_design_map_with_hostile_labels_saves(tmp_path):
    xs, ys = np.repeat([1.0, 2.0], 2), np.tile([0.1, 0.2], 2)
    table = {"index": np.arange(8), "controller": np.array(["PHD"] * 4 + ["PD"] * 4),
             "a": np.concatenate([xs, xs]), "b": np.concatenate([ys, ys]),
             "stable": np.array([1, 1, 0, 1, 1, 0, 0, 1], float), "overshoot_pct": np.arange(8.0)}
    figure = {"x": {"parameter": "a", "label": "$\\frac{$ [_x]"}, "y": {"parameter": "b", "label": "_y\n$"},
              "operating_point": {"a": 1.0, "b": 0.1}}
    path = design_map({"table": table, "figure": figure, "scenario": "$bad$ _name"}, tmp_path / "m.png")
    assert path.stat().st_size > 0


def test_figure_names_of_two_scenarios_must_differ():
    step = {"kind": "step"}
    with pytest.raises(ValueError, match="'T.1'.*'T 1'|'T 1'.*'T.1'"):
        check_distinct_figures([({**step, "name": "T.1"}, "a.yaml"), ({**step, "name": "T 1"}, "b.yaml")])
    with pytest.raises(ValueError, match="same figure files"):
        check_distinct_figures([({"kind": "hysteresis", "name": "H1"}, "a.yaml"),
                                ({"kind": "hysteresis", "name": "H2"}, "b.yaml")])
    check_distinct_figures([({**step, "name": "T.1"}, "a.yaml"), ({**step, "name": "T.2"}, "b.yaml"),
                            ({"kind": "stability", "name": "T.1"}, "c.yaml")])  # contrast: distinct names pass
    assert figure_key({**step, "name": "T.1-T.3"}) == "t_1_t_3"  # the bundled figures keep their names


STEP = {"kind": "step", "inertias": [1.0], "target": 1.0, "nominal_inertia": 1.0,
        "simulation": {"step": 1e-3, "stop_time": 0.5},
        "cases": [{"name": "A", "pd": {"k": 1.0, "b": 0.5}, "phd": {"k": 1.0, "beta": 0.5}}],
        "expect": [{"metric": "overshoot_pct", "where": {"controller": "PHD"}, "max": 100.0}]}


def test_check_refuses_colliding_figure_names_before_any_run(tmp_path):
    for file, name in (("a.yaml", "T.1"), ("b.yaml", "T 1")):
        (tmp_path / file).write_text(yaml.safe_dump({**STEP, "name": name}))
    done = cli("check", tmp_path / "a.yaml", tmp_path / "b.yaml", "--out", tmp_path / "figures",
               "--fmu-dir", tmp_path / "none")
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "T.1" in done.stderr and "T 1" in done.stderr, done.stderr
    assert not (tmp_path / "figures").exists()
