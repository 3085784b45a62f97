"""The ME-only C test FMUs "of other makers" (tests/support/me_fmus.py) are what they claim: each passes
`fmpy validate`, exposes the Model Exchange interface only, and fmpy.simulate_fmu(fmi_type='ModelExchange')
(CVode) reproduces the closed forms in their C sources; the failure FMUs fail as designed, seen through direct
FMI 2.0 calls (fmpy's FMU2Model). The master's own results on these FMUs are in
test_me_fmus_of_other_makers_master.py."""
from __future__ import annotations

import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from tests.support.me_fmus import KINDS, MODELS

pytestmark = pytest.mark.timeout(120)


# ---- closed forms (the C sources' heads) ------------------------------------------------------------------------
def bounce_times(g=9.81, e=0.7, h0=1.0, v_min=0.1) -> list[float]:
    """Impact times [s] of the ball dropped from h0 at rest; the last is the one after which it rests."""
    t = math.sqrt(2.0 * h0 / g)
    v = g * t
    times = [t]
    while e * v >= v_min:
        v *= e
        t += 2.0 * v / g
        times.append(t)
    return times


def stair_integral(t, period=1.0):
    n = np.floor(t / period + 1e-9)
    return period * n * (n - 1) / 2 + n * (t - n * period)


def oscillator(t, w=2.0, zeta=0.1, x0=1.0, v0=0.0, u=0.0):
    """(x, v) of x'' = -w^2 x - 2 zeta w x' + u for constant u, underdamped (zeta < 1)."""
    xe = u / w**2
    a, wd = zeta * w, w * math.sqrt(1 - zeta**2)
    c1, c2 = x0 - xe, (v0 + a * (x0 - xe)) / wd
    decay = np.exp(-a * t)
    x = xe + decay * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    v = decay * ((c2 * wd - a * c1) * np.cos(wd * t) - (c1 * wd + a * c2) * np.sin(wd * t))
    return x, v


def stiff(t, k=1e4, x0=1.0, v0=0.0):
    b = (x0 + v0) / (1 - k)
    a = x0 - b
    return a * np.exp(-t) + b * np.exp(-k * t), -a * np.exp(-t) - k * b * np.exp(-k * t)


# ---- the FMUs are valid ME-only FMUs -----------------------------------------------------------------------------
# parametrized by fixture name, so that tests/support/markers.py marks each as needing gcc
@pytest.mark.parametrize("fixture", [f"me_{kind}_fmu" for kind in KINDS], ids=KINDS)
def test_every_me_test_fmu_passes_fmpy_validate_and_is_model_exchange_only(request, fixture):
    fmu = request.getfixturevalue(fixture)
    kind = fixture[len("me_"):-len("_fmu")]
    assert validate_fmu(str(fmu.path)) == []
    assert fmu.md.modelExchange is not None and fmu.md.coSimulation is None
    assert fmu.md.numberOfEventIndicators == MODELS[kind].nz
    derivatives = fmu.md.derivatives
    assert derivatives and all(d.variable.derivative is not None for d in derivatives)
    assert all(d.variable.derivative.nominal is not None for d in derivatives)
    library = next(Path(fmu.unzipped).rglob("*.so"))
    exported = subprocess.run(["nm", "-D", "--defined-only", str(library)], capture_output=True, text=True,
                              check=True).stdout
    assert "fmi2GetDerivatives" in exported and "fmi2NewDiscreteStates" in exported
    assert "fmi2DoStep" not in exported  # no co-simulation interface, as a tool's ME-only export
    assert "model_calc" not in exported  # the model's own functions stay inside


def test_fmpy_validate_reports_a_broken_derivative_link(me_oscillator_fmu, tmp_path):
    """The case that must fail: the same FMU with a derivative= pointing at no variable is not clean."""
    broken = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(me_oscillator_fmu.path) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'derivative="2"', b'derivative="99"', 1)
                assert b'derivative="99"' in data
            dst.writestr(item, data)
    try:
        problems = validate_fmu(str(broken))
    except Exception as error:  # fmpy may refuse to read it at all: not clean either
        problems = [str(error)]
    assert problems


def test_fmpy_validate_command_line_is_clean(me_bouncing_ball_fmu):
    fmpy = shutil.which("fmpy")
    if fmpy is None:
        pytest.skip("the fmpy command is not on PATH")
    run = subprocess.run([fmpy, "validate", str(me_bouncing_ball_fmu.path)], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0 and "No problems found" in run.stdout


# ---- fmpy (CVode) reproduces the closed forms ---------------------------------------------------------------------
def event_times(result) -> np.ndarray:
    """Times fmpy recorded twice (before and after an event) with record_events=True."""
    t = result["time"]
    return t[1:][np.diff(t) == 0]


def test_bouncing_ball_bounces_at_the_closed_form_times_then_rests(me_bouncing_ball_fmu):
    result = simulate_fmu(str(me_bouncing_ball_fmu.path), fmi_type="ModelExchange", stop_time=3.0,
                          output_interval=0.01, record_events=True, relative_tolerance=1e-9)
    expected = bounce_times()
    assert len(expected) == 11
    np.testing.assert_allclose(event_times(result), expected, rtol=0, atol=1e-6)
    assert result["h"][-1] == 0.0 and result["v"][-1] == 0.0
    assert result["h"].min() >= -1e-6 and result["h"].max() <= 1.0 + 1e-12


def test_bouncing_ball_parameters_move_the_bounces(me_bouncing_ball_fmu):
    result = simulate_fmu(str(me_bouncing_ball_fmu.path), fmi_type="ModelExchange", stop_time=4.0,
                          output_interval=0.01, record_events=True, relative_tolerance=1e-9,
                          start_values={"g": 3.71, "e": 0.5, "h0": 2.0, "v_min": 0.05})
    np.testing.assert_allclose(event_times(result), bounce_times(3.71, 0.5, 2.0, 0.05), rtol=0, atol=1e-6)


def test_stair_steps_at_each_time_event_and_its_integral_is_piecewise_linear(me_stair_fmu):
    result = simulate_fmu(str(me_stair_fmu.path), fmi_type="ModelExchange", stop_time=5.0, output_interval=0.1,
                          record_events=True, relative_tolerance=1e-9)
    assert list(event_times(result)) == [1.0, 2.0, 3.0, 4.0, 5.0]
    t = result["time"]
    after = np.r_[False, np.diff(t) == 0]  # the row after each event carries the new step
    n = np.floor(t + 1e-9) - ((np.r_[np.diff(t) == 0, False]) & ~after)  # the row before an event: old step
    np.testing.assert_array_equal(result["stair"], n)
    np.testing.assert_allclose(result["x"], stair_integral(t), rtol=0, atol=1e-9)


def test_stair_period_parameter(me_stair_fmu):
    result = simulate_fmu(str(me_stair_fmu.path), fmi_type="ModelExchange", stop_time=1.0, output_interval=0.05,
                          record_events=True, start_values={"period": 0.25})
    np.testing.assert_allclose(event_times(result), [0.25, 0.5, 0.75, 1.0], rtol=0, atol=1e-12)
    assert result["x"][-1] == pytest.approx(stair_integral(1.0, 0.25), abs=1e-9)


@pytest.mark.parametrize("u", [0.0, 0.8])
def test_oscillator_follows_its_closed_form(me_oscillator_fmu, u):
    result = simulate_fmu(str(me_oscillator_fmu.path), fmi_type="ModelExchange", stop_time=10.0,
                          output_interval=0.05, relative_tolerance=1e-10, start_values={"u": u, "v0": 0.3})
    x, v = oscillator(result["time"], u=u, v0=0.3)
    np.testing.assert_allclose(result["x"], x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(result["v"], v, rtol=0, atol=1e-6)


def test_stiff_passes_with_cvode_and_blows_up_with_an_explicit_solver_at_a_big_step(me_stiff_fmu):
    cvode = simulate_fmu(str(me_stiff_fmu.path), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.01,
                         relative_tolerance=1e-8)
    x, v = stiff(cvode["time"])
    np.testing.assert_allclose(cvode["x"], x, rtol=0, atol=1e-6)
    # the case that must fail: forward Euler with h*k = 10 > 2 leaves its stability region
    euler = simulate_fmu(str(me_stiff_fmu.path), fmi_type="ModelExchange", solver="Euler", step_size=1e-3,
                         stop_time=0.1, output_interval=1e-3)
    assert not np.all(np.abs(euler["x"]) < 10.0)


def test_feedthrough_output_follows_the_input_at_once(me_feedthrough_fmu):
    """y = k*u + x: the dependencies name u, and a new u changes y at the same instant (no state change)."""
    md = me_feedthrough_fmu.md
    deps = {o.variable.name: sorted(d.name for d in o.dependencies) for o in md.outputs}
    assert deps == {"x": ["x"], "y": ["u", "x"]}
    result = simulate_fmu(str(me_feedthrough_fmu.path), fmi_type="ModelExchange", stop_time=5.0,
                          output_interval=0.05, relative_tolerance=1e-10, start_values={"u": 1.0, "x0": 0.5})
    t = result["time"]
    x = 1.0 + (0.5 - 1.0) * np.exp(-t)
    np.testing.assert_allclose(result["x"], x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(result["y"], 2.0 * 1.0 + x, rtol=0, atol=1e-6)
    with model(me_feedthrough_fmu) as fmu:
        fmu.enterContinuousTimeMode()
        fmu.setReal([md_vr(md, "u")], [3.0])
        assert fmu.getReal([md_vr(md, "y")]) == [2.0 * 3.0 + 0.0]


def test_step_event_fmu_asks_for_event_mode_when_its_level_is_stale(me_step_event_fmu):
    """fmpy calls fmi2CompletedIntegratorStep at each output point: the events come at the first output point
    after x = 1.3 t passes each integer, and after each the level is floor(x)."""
    result = simulate_fmu(str(me_step_event_fmu.path), fmi_type="ModelExchange", stop_time=4.5, output_interval=0.1,
                          record_events=True, start_values={"rate": 1.3})
    grid = np.round(np.arange(0, 46) * 0.1, 12)
    expected = [grid[np.argmax(1.3 * grid >= k - 1e-12)] for k in range(1, 6)]
    np.testing.assert_allclose(event_times(result), expected, rtol=0, atol=1e-12)
    after = np.r_[np.diff(result["time"]) != 0, True]  # the last row at each time
    np.testing.assert_array_equal(result["level"][after], np.floor(result["x"][after] + 1e-12))


# ---- direct FMI calls: state save/restore, and the failures as designed --------------------------------------------
def md_vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


class model:
    """An FMU2Model of an Fmu, instantiated and initialized (event mode after the initial event iteration)."""

    def __init__(self, fmu, start_values=None):
        self.fmu, self.start_values = fmu, start_values or {}

    def __enter__(self) -> FMU2Model:
        md = self.fmu.md
        self.instance = FMU2Model(guid=md.guid, unzipDirectory=str(self.fmu.unzipped),
                                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="test")
        self.instance.instantiate()
        self.instance.setupExperiment(startTime=0.0)
        for name, value in self.start_values.items():
            self.instance.setReal([md_vr(md, name)], [value])
        self.instance.enterInitializationMode()
        self.instance.exitInitializationMode()
        return self.instance

    def __exit__(self, *exc):
        self.instance.terminate()
        self.instance.freeInstance()


def test_fmu_state_get_set_and_serialize_restore_everything(me_bouncing_ball_fmu):
    md = me_bouncing_ball_fmu.md
    with model(me_bouncing_ball_fmu) as fmu:
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.setTime(0.2)
        fmu.setContinuousStates(np.array([0.5, -1.0]).ctypes.data_as(fmu_real_pointer()), 2)
        saved = fmu.getFMUState()
        blob = fmu.serializeFMUState(saved)
        fmu.setTime(0.3)
        fmu.setContinuousStates(np.array([0.1, -2.0]).ctypes.data_as(fmu_real_pointer()), 2)
        fmu.setFMUState(saved)
        assert fmu.getReal([md_vr(md, "h"), md_vr(md, "v")]) == [0.5, -1.0]
        fmu.setContinuousStates(np.array([0.1, -2.0]).ctypes.data_as(fmu_real_pointer()), 2)
        restored = fmu.deserializeFMUState(blob)
        fmu.setFMUState(restored)
        assert fmu.getReal([md_vr(md, "h"), md_vr(md, "v")]) == [0.5, -1.0]
        fmu.freeFMUState(saved)
        fmu.freeFMUState(restored)


def fmu_real_pointer():
    import ctypes

    return ctypes.POINTER(ctypes.c_double)


def derivatives(fmu, nx, t, x):
    import ctypes

    fmu.setTime(t)
    fmu.setContinuousStates((ctypes.c_double * nx)(*x), nx)
    dx = (ctypes.c_double * nx)()
    fmu.getDerivatives(dx, nx)
    return list(dx)


def indicators(fmu, nz):
    import ctypes

    z = (ctypes.c_double * nz)()
    fmu.getEventIndicators(z, nz)
    return list(z)


@pytest.mark.parametrize("h, bounces", [(-1e-9, True), (1e-7, True), (1e-3, False)])
def test_bouncing_ball_bounces_at_an_event_just_above_the_ground_but_not_in_the_air(me_bouncing_ball_fmu, h,
                                                                                   bounces):
    """An importer's root location may stop a little above h = 0: the bounce still happens there (h <= 1e-6 m),
    and not at an event met higher up."""
    md = me_bouncing_ball_fmu.md
    with model(me_bouncing_ball_fmu) as fmu:
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        derivatives(fmu, 2, 0.45, [h, -1.0])
        fmu.enterEventMode()
        info = fmu.newDiscreteStates()
        assert info[3] == bounces  # valuesOfContinuousStatesChanged
        assert fmu.getReal([md_vr(md, "h"), md_vr(md, "v")]) == ([0.0, 0.7] if bounces else [h, -1.0])


def test_nan_derivative_is_nan_from_t_fail_on(me_nan_derivative_fmu):
    with model(me_nan_derivative_fmu, {"t_fail": 0.5}) as fmu:
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        assert derivatives(fmu, 1, 0.49, [0.7]) == [-0.7]
        assert math.isnan(derivatives(fmu, 1, 0.5, [0.7])[0])
    with pytest.raises(Exception, match="t = 0.5"):  # fmpy's CVode cannot step past it
        simulate_fmu(str(me_nan_derivative_fmu.path), fmi_type="ModelExchange", stop_time=1.0)


def test_nan_event_indicator_is_nan_from_t_fail_on(me_nan_event_indicator_fmu):
    with model(me_nan_event_indicator_fmu, {"t_fail": 0.25}) as fmu:
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        assert derivatives(fmu, 1, 0.2, [0.5]) == [-0.5] and indicators(fmu, 1) == [1.5]
        derivatives(fmu, 1, 0.25, [0.5])
        assert math.isnan(indicators(fmu, 1)[0])


def test_no_convergence_event_iteration_never_converges_after_its_time_event(me_no_convergence_fmu):
    md = me_no_convergence_fmu.md
    with model(me_no_convergence_fmu) as fmu:
        info = fmu.newDiscreteStates()
        assert not info[0] and info[4] and info[5] == 0.5  # converged; next event time 0.5
        fmu.enterContinuousTimeMode()
        derivatives(fmu, 1, 0.5, [0.5])
        fmu.enterEventMode()
        assert all(fmu.newDiscreteStates()[0] for _ in range(1000))
        assert fmu.getReal([md_vr(md, "iterations")]) == [1000.0]


def test_blow_up_follows_its_closed_form_until_no_solver_can_go_on(me_blow_up_fmu):
    with pytest.raises(Exception, match=r"t = 0\.99"):
        simulate_fmu(str(me_blow_up_fmu.path), fmi_type="ModelExchange", stop_time=2.0)
    result = simulate_fmu(str(me_blow_up_fmu.path), fmi_type="ModelExchange", stop_time=0.9, output_interval=0.01,
                          relative_tolerance=1e-10)
    np.testing.assert_allclose(result["x"], 1.0 / (1.0 - result["time"]), rtol=1e-6)


def test_instantiating_as_co_simulation_is_refused(me_oscillator_fmu, tmp_path):
    from fmpy.fmi2 import FMU2Slave

    with pytest.raises(Exception):  # fmpy finds no fmi2DoStep, or the FMU refuses fmi2CoSimulation
        slave = FMU2Slave(guid=me_oscillator_fmu.md.guid, modelIdentifier="Oscillator", instanceName="cs",
                          unzipDirectory=str(extract(str(me_oscillator_fmu.path), str(tmp_path / "unzipped"))))
        slave.instantiate()
