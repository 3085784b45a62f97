"""`simulate X.fmu` on an FMI 3.0 co-simulation FMU without clocks takes fmpy simulate's defaults (fmpy 0.3.32,
`simulate_fmu`): the stop time (DefaultExperiment stopTime, else start + 1 s) and the output interval, which is its
communication step (stepSize doubled while the run has more than 1000 intervals, of the run as given: with
--stop-time too; without a stepSize fmpy.util.auto_interval). Held against fmpy itself: the same columns and rows,
times to 1e-12, values bit for bit where the values do not depend on the last bits of the step (fmpy passes
t_(n+1) - t_n, the master n*h exactly: the twins on a 2^-9 s grid, where both are exact, bit for bit too).
The FMI 2.0 rule (the stepSize as it is) is unchanged: the must-differ case."""
from __future__ import annotations

import shutil
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.formats.results import read_csv
from cosim.formats.sources import fmpy_cs_interval
from tests.support.cli_run import cli
from tests.support.fmi3_fixtures import controller_fmi3_fmu, plant_fmi3_fmu  # noqa: F401

pytestmark = pytest.mark.gcc


def _ours(tmp_path, fmu, *options):
    out = tmp_path / f"{fmu.stem}_{len(list(tmp_path.iterdir()))}.csv"
    done = cli("simulate", fmu, *options, "--out", out, "--quiet")
    assert done.returncode == 0, done.stderr
    return read_csv(out)


def _same(ours, theirs, bits: bool = True) -> None:
    assert [n.split(".", 1)[-1] for n in ours.dtype.names] == list(theirs.dtype.names)
    assert len(ours) == len(theirs), (len(ours), len(theirs))
    assert np.allclose(ours["time"], theirs["time"], rtol=0, atol=1e-12)
    for mine, name in zip(ours.dtype.names[1:], theirs.dtype.names[1:]):
        if bits:
            assert np.array_equal(ours[mine], theirs[name]), name
        else:
            assert np.allclose(ours[mine], theirs[name], rtol=1e-12, atol=1e-12), name


@pytest.mark.parametrize("kind, bits", [("stair", True), ("resource", True), ("failing", False)])
def test_test_fmus_of_other_makers_give_fmpys_default_rows(tmp_path, kind, bits, request):
    """Failing3's y = time: fmpy's 3 * 0.1 against the master's 0.3, so to 1e-12 there."""
    fmu = request.getfixturevalue(f"fmi3_{kind}_fmu").path
    _same(_ours(tmp_path, fmu), simulate_fmu(str(fmu)), bits)


def test_the_twins_default_grid_is_fmpys_doubled_step(tmp_path, controller_fmi3_fmu, plant_fmi3_fmu):
    """stopTime 2 s, stepSize 1 ms: fmpy steps 2 ms (1001 rows), and so does the master now."""
    for fmu, sets in ((plant_fmi3_fmu.path, {"tau_cmd": 1.5, "J": 0.3}), (controller_fmi3_fmu.path, {"q_des": 1.0})):
        theirs = simulate_fmu(str(fmu), start_values=sets)
        assert len(theirs) == 1001 and theirs["time"][1] == 0.002
        ours = _ours(tmp_path, fmu, *[f"--set={k}={v}" for k, v in sets.items()])
        _same(ours, theirs, bits=False)
    assert np.ptp(theirs["tau"]) == 0 and theirs["tau"][0] != 0  # the controller's torque: not a column of zeros


def test_stop_time_and_step_given_are_fmpys_stop_time_and_output_interval(tmp_path, plant_fmi3_fmu):
    fmu = plant_fmi3_fmu.path
    theirs = simulate_fmu(str(fmu), stop_time=5.0, start_values={"tau_cmd": 1.5})
    assert len(theirs) == 626 and theirs["time"][1] == 0.008  # 1 ms doubled three times for a 5 s run
    _same(_ours(tmp_path, fmu, "--stop-time", "5", "--set", "tau_cmd=1.5"), theirs, bits=False)
    h = 2.0 ** -9  # every grid time exact in binary: fmpy's steps are h exactly, as the master's
    theirs = simulate_fmu(str(fmu), stop_time=0.5, output_interval=h, start_values={"tau_cmd": 1.5})
    _same(_ours(tmp_path, fmu, "--stop-time", "0.5", "--step", repr(h), "--set", "tau_cmd=1.5"), theirs)
    assert theirs["q"][-1] > 0.01  # the arm moved


def test_an_fmu_without_step_size_takes_fmpys_automatic_interval(tmp_path, fmi3_stair_fmu):
    """stopTime 3 s and no stepSize: fmpy.util.auto_interval gives 5 ms (600 steps); the FMI 2.0 rule (500 steps)
    would give 6 ms."""
    fmu = tmp_path / "Stair3.fmu"
    with zipfile.ZipFile(fmi3_stair_fmu.path) as source, zipfile.ZipFile(fmu, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                start = text.index("<DefaultExperiment")
                end = text.index("/>", start) + 2
                data = text.replace(text[start:end], '<DefaultExperiment startTime="0.0" stopTime="3.0"/>').encode()
            target.writestr(item, data)
    theirs = simulate_fmu(str(fmu))
    assert len(theirs) == 601 and fmpy_cs_interval(0.0, 3.0, None) == 0.005
    _same(_ours(tmp_path, fmu), theirs)


@pytest.mark.parametrize("span", [0.01, 0.3, 1.0, 2.0, 3.0, 7.0, 20.0, 1000.0])
def test_the_automatic_interval_is_fmpys(span):
    from fmpy.util import auto_interval

    assert fmpy_cs_interval(0.0, span, None) == auto_interval(span)


def test_fmi2_fmus_keep_their_step_size_as_it_is(tmp_path, plant_native_fmu):
    """Must differ: the FMI 2.0 rule is the stepSize as it is (2001 rows), where fmpy doubles it (1001)."""
    ours = _ours(tmp_path, plant_native_fmu.path)
    assert len(ours) == 2001 and len(simulate_fmu(str(plant_native_fmu.path))) == 1001
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_the_model_exchange_grid_follows_the_stop_time_given_as_fmpys(tmp_path, me_oscillator_fmu):
    """A sibling: fmpy's ME output interval is of the run as given; --stop-time 2 gives 2 ms (1001 rows), not the
    grid of the DefaultExperiment's stop time."""
    fmu = me_oscillator_fmu.path
    theirs = simulate_fmu(str(fmu), stop_time=2.0, record_events=False)
    done = cli("simulate", fmu, "--stop-time", "2", "--out", tmp_path / "me.csv", "--quiet")
    assert done.returncode == 0, done.stderr
    ours = read_csv(tmp_path / "me.csv")
    assert len(theirs) == 1001 and len(ours) == len(theirs)
    assert np.allclose(ours["time"], theirs["time"], rtol=0, atol=1e-12)
