"""Plots draw discrete variables as steps (each value held until the next sample, as fmpy draws every column
that is not floating point) and find the units: the result's own, a dict, an FMU, a model description.

References: fmpy's rule (non-float columns and Real variables of variability discrete: steps), fmpy.simulate_fmu's
own typed result (int32 Integer columns), the variabilities and units written in StairFmu's modelDescription.xml."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from cosim.formats.inspect_files import fmi_text, format_system
from cosim.formats.plotting import plot_result


def lines_of(figure) -> dict:
    return {line.get_label(): line for ax in figure.axes for line in ax.get_lines()}


def table(**columns):
    names = list(columns)
    result = np.zeros(4, dtype=[(n, np.asarray(v).dtype) for n, v in columns.items()])
    for n in names:
        result[n] = columns[n]
    return result


def test_typed_and_discrete_columns_are_steps_and_continuous_reals_are_lines():
    result = table(time=[0.0, 0.5, 1.0, 1.5], count=np.array([0, 1, 2, 2], dtype=np.int32),
                   on=np.array([False, True, True, False]), held=[0.0, 1.0, 1.0, 3.0], q=[0.0, 0.1, 0.4, 0.9])
    figure = plot_result(result, {}, discrete=["held"])
    lines = lines_of(figure)
    assert {name: line.get_drawstyle() for name, line in lines.items()} == {
        "count": "steps-post", "on": "steps-post", "held": "steps-post", "q": "default"}
    assert lines["on"].get_ydata().tolist() == [0.0, 1.0, 1.0, 0.0]  # Booleans drawn as 0 and 1
    assert lines["count"].get_ydata().tolist() == [0.0, 1.0, 2.0, 2.0]
    # steps-post: the drawn path holds each value until the next time (x repeats, y jumps after)
    path = lines["held"]._get_transformed_path().get_fully_transformed_path()
    assert len(path.vertices) == 2 * len(result) - 1


def test_float_columns_of_an_unknown_result_are_lines():
    """The must-fail side: without the FMU nothing says a float column is discrete."""
    result = table(time=[0.0, 1.0, 2.0, 3.0], held=[0.0, 1.0, 1.0, 3.0])
    assert lines_of(plot_result(result, {}))["held"].get_drawstyle() == "default"


@pytest.fixture(scope="module")
def stair_run(stair_fmu):
    """fmpy's own result of StairFmu: a float y, a discrete Real no_set_prior and an int32 counter."""
    return simulate_fmu(str(stair_fmu.path), stop_time=1.0, output_interval=0.2,
                        output=["y", "no_set_prior", "counter"])


def test_fmpys_typed_result_with_the_model_description(stair_fmu, stair_run):
    assert stair_run.dtype["counter"] == np.int32  # fmpy's typed column, as this project's results will be
    md = read_model_description(str(stair_fmu.path))
    variability = {v.name: (v.type, v.variability) for v in md.modelVariables}
    assert variability["no_set_prior"] == ("Real", "discrete") and variability["y"] == ("Real", "continuous")
    lines = lines_of(plot_result(stair_run, md))
    assert {n: l.get_drawstyle() for n, l in lines.items()} == {
        "y": "default", "no_set_prior": "steps-post", "counter": "steps-post"}
    lines = lines_of(plot_result(stair_run, {}))  # without it: only the typed column
    assert {n: l.get_drawstyle() for n, l in lines.items()} == {
        "y": "default", "no_set_prior": "default", "counter": "steps-post"}


def test_units_from_an_fmu_file_as_plot_units_from_does(tmp_path, stair_fmu):
    from cosim.master.execution import SimulationResult

    rows = np.zeros(3, dtype=[("time", float), ("StairFmu.no_set_prior", float), ("StairFmu.y", float)])
    figure = plot_result(rows, stair_fmu.path)
    assert lines_of(figure)["StairFmu.no_set_prior"].get_drawstyle() == "steps-post"
    assert lines_of(figure)["StairFmu.y"].get_drawstyle() == "default"
    with pytest.raises(ValueError, match=r"units=42 is not allowed; give a dict"):
        plot_result(rows, 42)
    own = rows.view(SimulationResult)
    own.units, own.discrete = {"time": "s", "StairFmu.y": "m", "StairFmu.no_set_prior": "1"}, ("StairFmu.y",)
    figure = plot_result(own[1:])  # the units and the discrete columns travel with the view
    assert sorted(ax.get_ylabel() for ax in figure.axes) == ["[1]", "[m]"]
    assert lines_of(figure)["StairFmu.y"].get_drawstyle() == "steps-post"


def test_a_result_without_units_warns_once_and_still_plots():
    result = table(time=[0.0, 1.0, 2.0, 3.0], x=[0.0, 1.0, 2.0, 3.0])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        figure = plot_result(result)
    assert len(caught) == 1 and "units=" in str(caught[0].message)
    assert figure.axes[0].get_ylabel() == "(no unit)" and len(lines_of(figure)) == 1


def test_system_info_spells_booleans_as_fmi():
    assert (fmi_text(True), fmi_text(False), fmi_text(None), fmi_text(2.5), fmi_text(-3)) == \
        ("true", "false", "", "2.5", "-3")
    info = {"file": "s.yaml", "kind": "system", "components": [], "connections": [], "record": [],
            "parameterSets": {"ctrl": {"armed": False, "k": 30.0}}, "signals": {}, "experiment": {}}
    assert "    ctrl: armed = false, k = 30" in format_system(info).splitlines()
