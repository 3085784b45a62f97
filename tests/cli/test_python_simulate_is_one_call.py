"""`cosim.simulate(FILE | System, **settings)`: one call as fmpy.simulate_fmu is, the result with its units.

References: fmpy.simulate_fmu on the same FMU (in its own process), the FMUs' model descriptions read by fmpy,
closed forms of gains in a chain, and the DefaultExperiment written in a test FMU's XML."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

import cosim
from cosim import ConfigurationError, SimulationConfig
from tests.support.cli_run import cli, fmpy_simulate

H = 2.0 ** -10  # every grid time exact in binary: fmpy's n*h and this master's times agree bit for bit
INPUTS = np.array([(0.0, 0.2, 0.0, 0.0, 0.0), (0.05, 0.7, 1.0, 0.1, -0.4), (0.1, 0.7, 1.0, 0.3, 0.2),
                   (0.2, 1.0, 0.0, 0.9, 1.1)], dtype=[("time", float), ("q_des", float), ("qd_des", float),
                                                      ("q", float), ("qd", float)])


def test_an_fmu_with_fmpy_keywords_equals_fmpy_simulate_fmu_and_carries_units(controller_fmu, tmp_path):
    start = {"law": 2, "k": 30.0, "b": 1.83}
    ours = cosim.simulate(str(controller_fmu.path), start_values=start, input=INPUTS, output=["tau"],
                          step_size=H, stop_time=0.25)
    theirs = fmpy_simulate(controller_fmu.path, tmp_path, start_values=start, input=INPUTS, output=["tau"],
                           output_interval=H, stop_time=0.25)
    assert len(ours) == len(theirs) == 257
    assert ours["time"].tolist() == theirs["time"].tolist()
    assert ours["PHDController.tau"].tolist() == theirs["tau"].tolist()
    assert np.ptp(theirs["tau"]) > 10.0  # the inputs moved the torque: not a comparison of two constants
    md = read_model_description(str(controller_fmu.path))
    tau = next(v for v in md.modelVariables if v.name == "tau")
    assert ours.units == {"time": "s", "PHDController.tau": tau.unit or tau.declaredType.unit} == \
        {"time": "s", "PHDController.tau": "N.m"}


def test_units_survive_slicing_rows_a_column_and_a_selection(plant_fmu):
    result = cosim.simulate(Path(plant_fmu.path), start_values={"tau_cmd": 1.0}, stop_time=0.1, output="q*")
    expected = {"time": "s", **{f"ArmPlant.{v.name}": v.unit or v.declaredType.unit
                                for v in read_model_description(str(plant_fmu.path)).modelVariables
                                if v.name.startswith("q")}}
    assert result.units == expected and expected["ArmPlant.q"] == "rad"
    for view in (result[::10], result["ArmPlant.q"], result[["time", "ArmPlant.q"]], result[3:5]):
        assert view.units == expected
    assert cosim.plot_result(result[::2]).axes[0].get_ylabel() == "[rad]"


def test_without_settings_the_fmus_default_experiment_runs(stair_fmu):
    """StairFmu's XML: DefaultExperiment startTime 0, stopTime 10, stepSize 0.2; no_set_prior is a discrete Real,
    counter an Integer output (recorded after the Reals, as fmpy)."""
    result = cosim.simulate(stair_fmu.path)
    assert result["time"].tolist() == [float(Fraction(n, 5)) for n in range(51)]
    assert result.discrete == ("StairFmu.no_set_prior", "StairFmu.counter")


@pytest.fixture(scope="module")
def chain(tmp_path_factory, gain_fmu):
    """A system file: a constant 1.5 into a gain of 2 into a gain of 3 (y2 = 9.0), and its SSP."""
    folder = tmp_path_factory.mktemp("chain")
    path = folder / "chain.yaml"
    path.write_text(f"""components:
  g1: {{fmu: {gain_fmu.path}, start: {{k: 2.0}}}}
  g2: {{fmu: {gain_fmu.path}, start: {{k: 3.0}}}}
connections:
  - {{from: g1.y, to: g2.u}}
signals:
  g1.u: {{kind: constant, value: 1.5}}
experiment: {{stop_time: 0.5, step: 0.1}}
""")
    assert cli("ssp", path, "--out", folder / "chain.ssp").returncode == 0
    return path


def test_a_system_file_and_its_ssp_run_from_python(chain):
    for source in (chain, str(chain), chain.with_suffix(".ssp")):
        result = cosim.simulate(source)
        assert result["g2.y"].tolist() == [9.0] * 6 and result["g1.y"].tolist() == [3.0] * 6, source
        assert result["time"].tolist() == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    result = cosim.simulate(chain, start_values={"g2.k": 4.0}, stop_time=1.0, output_interval=0.5, output="g2.y")
    assert result.dtype.names == ("time", "g2.y") and result["g2.y"].tolist() == [12.0] * 3


def test_a_system_runs_with_or_without_a_config(chain):
    system, _ = cosim.read_system_file(chain)
    config = SimulationConfig(stop_time=0.3, step=0.1)
    from cosim.master.execution import simulate as master_simulate

    ours, master = cosim.simulate(system, config), master_simulate(system, config)
    assert ours.tolist() == master.tolist() and ours.dtype == master.dtype
    assert ours.units == {"time": "s", "g1.y": "", "g2.y": ""}
    assert cosim.simulate(system, config, start_values={"g1.k": 1.0})["g2.y"].tolist() == [4.5] * 4
    with pytest.raises(ConfigurationError, match=r"no default stop time: give stop_time$"):
        cosim.simulate(system)  # the gain FMU declares no DefaultExperiment, the System none either
    assert cosim.simulate(system, stop_time=0.2, step_size=0.1)["g2.y"].tolist() == [9.0] * 3


@pytest.mark.parametrize("keywords,words", [
    ({"step_size": -1.0}, ["step_size = -1.0", "> 0"]),
    ({"stop_time": float("nan")}, ["stop_time = nan", "finite number"]),
    ({"stop_time": 0.5, "step_size": 0.3}, ["step_size = 0.3", "does not divide"]),
    ({"start_values": {"g1.kk": 1.0}}, ["start_values", "g1.kk", "did you mean 'k'"]),
    ({"start_values": {"g1.k": "abc"}}, ["start_values g1.k=abc: g1.k = 'abc' is not allowed",
                                         "it is a Real and needs a finite number"]),
    ({"start_values": {"g1.k": [1.0]}}, ["start_values['g1.k'] = [1.0]", "finite number, True/False, or text"]),
    ({"start_values": [("g1.k", 1.0)]}, ["start_values = [('g1.k', 1.0)]", "give a dict"]),
    ({"output": "zz*"}, ["output 'zz*' matches no variable", "g1.u"]),
    ({"output": 3}, ["output = 3", "list of names"]),
    ({"input": np.zeros(3)}, ["input = array", "column 'time' first"]),
    ({"interpolation": "cubic"}, ["interpolation = 'cubic'", "['auto', 'hold', 'linear']"]),
    ({"algorithm": "newton"}, ["algorithm = 'newton'", "gauss-seidel"]),
    ({"output_interval": 0.15}, ["output_interval 0.15", "whole multiple"]),
    ({"config": "fast"}, ["config = 'fast'", "SimulationConfig"]),
    ({"progress": "yes"}, ["progress = 'yes'", "True or False"]),
    ({"stop_time": 10 ** 400}, ["stop_time = an integer of 401 digits", "finite number"]),  # was OverflowError
    ({"timeout": -10 ** 400}, ["timeout = an integer of 401 digits", "finite number"]),
    ({"stop_tme": 1.0}, ["'stop_tme' is not a keyword of simulate()", "did you mean 'stop_time'"]),  # was TypeError
    ({"relative_tolerance": 1e-6}, ["'relative_tolerance' is an option of fmpy.simulate_fmu"]),
])
def test_a_bad_argument_is_one_line_naming_it_and_what_is_allowed(chain, keywords, words):
    with pytest.raises(ConfigurationError) as caught:
        cosim.simulate(chain, **keywords)
    message = str(caught.value)
    assert "\n" not in message and "--" not in message, message  # the keywords, not the command line's options
    for word in words:
        assert word in message, (word, message)


def test_an_unknown_keyword_is_a_type_error_too_and_fmpy_only_keywords_are_fmpys():
    """Every keyword of fmpy.simulate_fmu is taken here or named as fmpy's (read from fmpy's own signature)."""
    import inspect

    import fmpy

    from cosim.api import FMPY_ONLY_KEYWORDS

    ours = set(inspect.signature(cosim.simulate).parameters)
    theirs = set(inspect.signature(fmpy.simulate_fmu).parameters) - {"filename"}
    assert set(FMPY_ONLY_KEYWORDS) == theirs - ours and not set(FMPY_ONLY_KEYWORDS) & ours
    for name in ("validate", "record_events", "debug_logging"):
        with pytest.raises(TypeError, match=f"'{name}' is an option of fmpy.simulate_fmu"):
            cosim.simulate("any.fmu", **{name: True})


def test_a_source_that_is_no_file_or_system_is_refused(tmp_path):
    (tmp_path / "adir.fmu").mkdir()
    for source, words in ((42, "source = 42"), (tmp_path / "chain.yaml", "does not exist"),
                          (tmp_path / "x.txt", "expected an .fmu, an .ssp or a system file"),
                          ("", "is an empty path"), (tmp_path / "adir.fmu", "is a folder"),
                          ("/dev/null", "is a character device")):
        if source == tmp_path / "x.txt":
            source.write_text("")
        with pytest.raises(ConfigurationError, match=words):
            cosim.simulate(source)


def test_the_rows_of_a_stopped_run_carry_the_units_too(plant_fmu):
    from cosim.master.execution import RunTimeout

    with pytest.raises(RunTimeout) as caught:  # 10**6 steps of the Python plant take far longer than 0.2 s
        cosim.simulate(plant_fmu.path, stop_time=1000.0, step_size=1e-3, output="q", timeout=0.2)
    rows = caught.value.result
    assert 0 < len(rows) < 10**6 and rows.units == {"time": "s", "ArmPlant.q": "rad"}
