"""No run has more than MAX_STEPS macro steps (cosim.master.time_grid, the one place of the bound): whatever builds
the grid (simulate's options, an FMU's or SSP's DefaultExperiment, a system file's experiment, cosim.simulate, a
SimulationConfig) is refused up front in one line naming the option or the file and attribute, the value, the step
count and the bound, exit 2, with nothing written; a run at exactly the bound is accepted (closed form), one more
step is not. Also: no non-finite number is read from a system or signals file (a ramp's duration too)."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.errors import ConfigurationError
from cosim.master.execution import SimulationConfig
from cosim.master.system import Component, System
from cosim.master.time_grid import MAX_STEPS

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args, cwd=None) -> tuple[int, str, float]:
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=60, cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT)})
    return done.returncode, done.stderr, time.monotonic() - start


def _refused(code, err, seconds, *names) -> None:
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert f"at most {MAX_STEPS}" in lines[0] and "macro steps" in lines[0], lines[0]
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert seconds < 30


def _with_experiment(fmu: Path, out: Path, experiment: str) -> Path:
    """A copy of `fmu` whose DefaultExperiment is `experiment` (attributes as XML text)."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(out, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"<DefaultExperiment[^>]*/>", f"<DefaultExperiment {experiment}/>".encode(), data)
            target.writestr(item, data)
    return out


@pytest.mark.parametrize("options, named", [
    (["--stop-time", "1e300", "--step", "1"], ["--stop-time 1e+300", "--step 1.0", "1e+300 macro steps"]),
    (["--step", "1e-300"], ["--step 1e-300", "DefaultExperiment stopTime = 1.0"]),
    (["--stop-time", str(MAX_STEPS * 0.5 + 0.5), "--step", "0.5"], ["10000001 macro steps"]),
    (["--stop-time", "1e300", "--step", "1", "--output-interval", "1e299"], ["--stop-time 1e+300"]),
], ids=["1e300 s", "1e-300 s step", "one step over", "output interval"])
def test_simulate_refuses_a_run_beyond_the_bound_by_its_options(end_fmu, tmp_path, options, named):
    out = tmp_path / "rows.csv"
    _refused(*_cli("simulate", end_fmu.path, *options, "--out", out), *named)
    assert not out.exists()


def test_simulate_refuses_an_fmu_whose_default_experiment_is_beyond_the_bound(end_fmu, tmp_path):
    fmu = _with_experiment(end_fmu.path, tmp_path / "EndFmu.fmu", 'startTime="0" stopTime="1e300" stepSize="1"')
    _refused(*_cli("simulate", fmu, "--out", tmp_path / "r.csv"), "EndFmu.fmu DefaultExperiment stopTime = 1e+300")


def test_simulate_refuses_an_ssp_whose_default_experiment_is_beyond_the_bound(end_fmu, tmp_path):
    from cosim.formats.ssp import write_ssp

    ssp = write_ssp(System(components=(Component("e", end_fmu.path, {}),)), tmp_path / "far.ssp", stop_time=1e300)
    _refused(*_cli("simulate", ssp, "--step", "1", "--out", tmp_path / "r.csv"), "far.ssp DefaultExperiment stopTime")


def test_simulate_refuses_a_system_file_whose_experiment_is_beyond_the_bound(end_fmu, tmp_path):
    (tmp_path / "far.yaml").write_text(f"components:\n  e: {{fmu: {end_fmu.path}}}\n"
                                       "experiment: {stop_time: 1.0e+300, step: 0.5}\n")
    _refused(*_cli("simulate", "far.yaml", "--out", "r.csv", cwd=tmp_path), "far.yaml experiment.stop_time = 1e+300",
             "far.yaml experiment.step = 0.5")


def test_a_run_at_exactly_the_bound_is_accepted_and_one_more_step_is_not():
    """The closed form: (stop - start) / step = MAX_STEPS exactly with a step of 0.5 s (binary-exact)."""
    assert SimulationConfig(stop_time=MAX_STEPS * 0.5, step=0.5).steps() == MAX_STEPS
    assert SimulationConfig(stop_time=MAX_STEPS * 0.5 + 10, step=0.5, start_time=10).steps() == MAX_STEPS
    for stop, step in ((MAX_STEPS * 0.5 + 0.5, 0.5), (1e300, 1.0), (1.0, 1e-300), (1e308, 5e-324)):
        with pytest.raises(ValueError, match=f"at most {MAX_STEPS}"):
            SimulationConfig(stop_time=stop, step=step).steps()


def test_the_python_api_refuses_a_run_beyond_the_bound_by_its_keywords(end_fmu):
    import cosim

    with pytest.raises(ConfigurationError, match=f"macro steps; at most {MAX_STEPS}"):
        cosim.simulate(end_fmu.path, stop_time=1e300, step_size=1.0)
    with pytest.raises(ConfigurationError, match=f"at most {MAX_STEPS}"):
        cosim.simulate(System(components=(Component("e", end_fmu.path, {}),)),
                       SimulationConfig(stop_time=1.0, step=1e-300))


@pytest.mark.parametrize("signal, key", [
    ("{kind: ramp, slope: 1.0, duration: .inf}", "duration"),
    ("{kind: ramp, slope: 1.0, duration: -.inf}", "duration"),
    ("{kind: ramp, slope: 1.0, duration: .nan}", "duration"),
    ("{kind: constant, value: .inf}", "value"),
    ("{kind: table, times: [0.0, .inf], values: [0.0, 1.0]}", "times[1]"),
], ids=["inf duration", "-inf duration", "nan duration", "inf value", "inf table time"])
@pytest.mark.parametrize("where", ["system file", "signals file"])
def test_no_non_finite_number_is_read_from_a_system_or_signals_file(stair_fmu, tmp_path, signal, key, where):
    system = f"components:\n  a: {{fmu: {stair_fmu.path}}}\nexperiment: {{stop_time: 1.0, step: 0.1}}\n"
    extra = []
    if where == "system file":
        system += f"signals:\n  a.u: {signal}\n"
    else:
        (tmp_path / "sig.yaml").write_text(f"signals:\n  a.u: {signal}\n")
        extra = ["--signals", "sig.yaml"]
    (tmp_path / "s.yaml").write_text(system)
    code, err, _ = _cli("simulate", "s.yaml", *extra, "--out", "r.csv", cwd=tmp_path)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f"a.u.{key}" in err and "finite" in err, err
    assert not (tmp_path / "r.csv").exists()


def test_a_ramp_that_never_ends_leaves_its_duration_out_and_runs(stair_fmu, tmp_path):
    """The contrast: no duration is a ramp forever; a signals file written by the tool says so
    without .inf, and reads back."""
    from cosim.formats.signals_file import read_signals_file, write_signals_file
    from cosim.master.signals import Ramp

    written = write_signals_file(tmp_path / "w.yaml", {"a.u": Ramp(slope=1.0)})
    assert "inf" not in written.read_text()
    assert read_signals_file(written)[0]["a.u"] == Ramp(slope=1.0)
    (tmp_path / "s.yaml").write_text(f"components:\n  a: {{fmu: {stair_fmu.path}}}\n"
                                     "signals:\n  a.u: {kind: ramp, slope: 1.0}\nrecord: [a.u]\n"
                                     "experiment: {stop_time: 1.0, step: 0.1}\n")
    code, err, _ = _cli("simulate", "s.yaml", "--out", "r.csv", "--quiet", cwd=tmp_path)
    assert code == 0, err
    from cosim.formats.results import read_csv

    rows = read_csv(tmp_path / "r.csv")
    assert np.allclose(np.diff(rows["a.u"][1:]), 0.1)  # still rising at the end: slope 1 at a 0.1 s step
