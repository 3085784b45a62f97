"""The master integrates ME-only FMUs of other makers (tests/support/me_fmus.py) as fmpy does and as their closed
forms say: bounce times, time events exactly, the oscillator with CVode and with RK4 (bit for bit the RK4 of
contract 1, its error scaling as h^4), the stiff system (CVode passes, RK4 at a big step diverges exactly as its
amplification factor predicts), the feedthrough ME FMU between two co-simulation FMUs, and the failure FMUs
through the command line (exit 1, rows kept, one line naming the component, what failed and the time). The FMUs
themselves are proven in test_me_fmus_of_other_makers.py."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim import Component, Connection, Constant, SimulationConfig, Step, System, simulate
from cosim.formats.results import read_csv
from tests.master.test_me_fmus_of_other_makers import bounce_times, oscillator, stair_integral, stiff
from tests.support.cli_run import cli

pytestmark = pytest.mark.timeout(300)

G = 9.81


def run(fmu, stop_time, step, start=None, name="m", **solver):
    """The master on one ME component `name` (start values `start`), solver options as SimulationConfig's."""
    system = System(components=(Component(name, fmu.path, dict(start or {})),))
    return simulate(system, SimulationConfig(stop_time=stop_time, step=step, **solver))


def fmpy_run(fmu, stop_time, step, start=None, rtol=None):
    """fmpy.simulate_fmu on the same FMU with CVode and the same relative tolerance, output every `step`, with
    its rows at events (before and after each)."""
    return simulate_fmu(str(fmu.path), fmi_type="ModelExchange", stop_time=stop_time, output_interval=step,
                        relative_tolerance=rtol, start_values=dict(start or {}), record_events=True)


def fmpy_events(result) -> np.ndarray:
    """The times fmpy recorded twice (before and after an event)."""
    t = result["time"]
    return t[1:][np.diff(t) == 0]


def fmpy_at(result, times) -> np.ndarray:
    """fmpy's rows at the given communication points: at an event there, the row after it."""
    t = result["time"]
    rows = np.searchsorted(t, np.asarray(times) + 1e-12, side="right") - 1
    np.testing.assert_allclose(t[rows], times, rtol=0, atol=1e-12)
    return result[rows]


# ---- bouncing ball: state events ----------------------------------------------------------------------------------
def impacts_seen_from_flight_rows(t, h, v, expected):
    """For every closed-form impact t_k: the impact times the rows strictly between t_(k-1) and t_k predict by the
    free flight through their (h, v): t + (v + sqrt(v^2 + 2 g h)) / g. Each entry: (t_k, predictions)."""
    out = []
    previous = 0.0
    for tk in expected:
        rows = (t > previous + 1e-6) & (t < tk - 1e-6)
        out.append((tk, t[rows] + (v[rows] + np.sqrt(v[rows] ** 2 + 2 * G * h[rows])) / G))
        previous = tk
    return out


@pytest.mark.parametrize("solver", [{"solver": "cvode", "rtol": 1e-9}, {"solver": "rk4", "rk4_step": 1e-3},
                                    {"solver": "dopri5", "rtol": 1e-9}], ids=["cvode", "rk4", "dopri5"])
def test_bouncing_ball_bounces_at_the_closed_form_times_and_rests(me_bouncing_ball_fmu, solver):
    result = run(me_bouncing_ball_fmu, 3.0, 0.01, **solver)
    t, h, v = result["time"], result["m.h"], result["m.v"]
    expected = bounce_times()
    # RK4 integrates the parabola exactly; only the located event time differs (bisection, <= 1e-10 s)
    tolerance = 1e-8 if solver["solver"] == "rk4" else 1e-6
    for tk, predictions in impacts_seen_from_flight_rows(t, h, v, expected):
        assert len(predictions) >= 2, tk
        np.testing.assert_allclose(predictions, tk, rtol=0, atol=tolerance)
    resting = t > expected[-1] + 1e-6
    assert resting.sum() > 40 and np.all(h[resting] == 0.0) and np.all(v[resting] == 0.0)


def test_bouncing_ball_equals_fmpy_with_the_same_solver_and_tolerance(me_bouncing_ball_fmu):
    """The impacts the master's rows predict are fmpy's event times, and the rows are fmpy's, within 1e-6."""
    ours = run(me_bouncing_ball_fmu, 3.0, 0.01, solver="cvode", rtol=1e-9)
    theirs = fmpy_run(me_bouncing_ball_fmu, 3.0, 0.01, rtol=1e-9)
    events = fmpy_events(theirs)
    assert len(events) == len(bounce_times())
    for tk, predictions in impacts_seen_from_flight_rows(ours["time"], ours["m.h"], ours["m.v"], events):
        np.testing.assert_allclose(predictions, tk, rtol=0, atol=1e-6)
    same = fmpy_at(theirs, ours["time"])
    np.testing.assert_allclose(ours["m.h"], same["h"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(ours["m.v"], same["v"], rtol=0, atol=1e-5)


def test_a_wrong_restitution_moves_the_bounces_beyond_the_tolerance(me_bouncing_ball_fmu):
    """The case that must fail: the same check against another e's closed form does not pass."""
    result = run(me_bouncing_ball_fmu, 3.0, 0.01, {"e": 0.69}, solver="cvode", rtol=1e-9)
    worst = max(np.abs(p - tk).max(initial=0.0) for tk, p in
                impacts_seen_from_flight_rows(result["time"], result["m.h"], result["m.v"], bounce_times()[:5]))
    assert worst > 1e-3


# ---- stair: time events --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("solver", [{"solver": "rk4"}, {"solver": "cvode", "rtol": 1e-9},
                                    {"solver": "dopri5", "rtol": 1e-9}], ids=["rk4", "cvode", "dopri5"])
@pytest.mark.parametrize("step", [0.3, 0.1])
def test_stair_steps_exactly_at_its_time_events(me_stair_fmu, solver, step):
    """Step 0.3: the events fall inside macro steps and must be integrated to exactly (x is piecewise linear: any
    step across an event would be off by O(step)); step 0.1: they fall on communication points (contract 2), and
    the row there already shows the new step (contract 3)."""
    stop = 4.8 if step == 0.3 else 5.0
    result = run(me_stair_fmu, stop, step, **solver)
    t = result["time"]
    np.testing.assert_array_equal(result["m.stair"], np.floor(t + 1e-9))
    np.testing.assert_allclose(result["m.x"], stair_integral(t), rtol=0, atol=1e-12 if solver["solver"] == "rk4"
                               else 1e-9)


def test_stair_equals_fmpy(me_stair_fmu):
    ours = run(me_stair_fmu, 5.0, 0.1, solver="cvode", rtol=1e-9)
    theirs = fmpy_run(me_stair_fmu, 5.0, 0.1, rtol=1e-9)
    assert list(fmpy_events(theirs)) == [1.0, 2.0, 3.0, 4.0, 5.0]
    same = fmpy_at(theirs, ours["time"])
    np.testing.assert_array_equal(ours["m.stair"], same["stair"])
    np.testing.assert_allclose(ours["m.x"], same["x"], rtol=0, atol=1e-9)


# ---- step events -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("solver", [{"solver": "rk4", "rk4_step": 0.03}, {"solver": "cvode", "rtol": 1e-9},
                                    {"solver": "dopri5", "rtol": 1e-9}], ids=["rk4", "cvode", "dopri5"])
def test_step_events_keep_the_level_up_to_date_at_every_row(me_step_event_fmu, solver):
    """fmi2CompletedIntegratorStep asks for event mode when floor(x) moved; the master handles it before the row
    is read, so level == floor(x) in every row (a master that ignored step events would keep level 0), as fmpy's
    rows after its events."""
    result = run(me_step_event_fmu, 4.5, 0.1, {"rate": 1.3}, **solver)
    np.testing.assert_allclose(result["m.x"], 1.3 * result["time"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(result["m.level"], np.floor(result["m.x"] + 1e-12))
    assert result["m.level"][-1] == 5.0
    theirs = fmpy_at(fmpy_run(me_step_event_fmu, 4.5, 0.1, {"rate": 1.3}, rtol=1e-9), result["time"])
    np.testing.assert_array_equal(result["m.level"], theirs["level"])


# ---- oscillator: non-stiff -----------------------------------------------------------------------------------------
OSC = {"u": 0.8, "v0": 0.3}


def test_oscillator_with_cvode_equals_the_closed_form_and_fmpy(me_oscillator_fmu):
    ours = run(me_oscillator_fmu, 10.0, 0.05, OSC, solver="cvode", rtol=1e-9)
    x, v = oscillator(ours["time"], u=0.8, v0=0.3)
    np.testing.assert_allclose(ours["m.x"], x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ours["m.v"], v, rtol=0, atol=1e-6)
    theirs = fmpy_at(fmpy_run(me_oscillator_fmu, 10.0, 0.05, OSC, rtol=1e-9), ours["time"])
    np.testing.assert_allclose(ours["m.x"], theirs["x"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(ours["m.v"], theirs["v"], rtol=0, atol=1e-6)


def test_oscillator_with_dopri5_follows_the_closed_form_to_its_tolerance(me_oscillator_fmu):
    """dopri5's error against the closed form falls with its rtol (a solver that ignored rtol would not), and at
    rtol 1e-9 it is within 1e-7 (measured 2e-9)."""
    errors = []
    for rtol in (1e-4, 1e-6, 1e-9):
        ours = run(me_oscillator_fmu, 10.0, 0.5, OSC, solver="dopri5", rtol=rtol)
        x, _ = oscillator(ours["time"], u=0.8, v0=0.3)
        errors.append(np.max(np.abs(ours["m.x"] - x)))
    assert errors[0] > 30 * errors[1] > 30 * 30 * errors[2], errors
    assert errors[2] < 1e-7, errors


def contract_rk4(times, step, x, v, rk4_step, w=2.0, zeta=0.1, u=0.8, reordered=False):
    """The oscillator integrated by contract 1's RK4 over each macro step from the communication point t_n to
    t_n + step (the span a co-simulation doStep(t_n, step) integrates), in its exact order of floating-point
    operations, with the C model's derivative expression."""
    def f(x, v):
        return v, -w * w * x - 2.0 * zeta * w * v + u

    xs, vs = [x], [v]
    for t0 in times[:-1]:
        d = (t0 + step) - t0
        n = max(1, math.ceil(d / rk4_step - 1e-9))
        h = d / n
        h2, h6 = 0.5 * h, h / 6.0
        for _ in range(n):
            k1 = f(x, v)
            k2 = f(x + h2 * k1[0], v + h2 * k1[1])
            k3 = f(x + h2 * k2[0], v + h2 * k2[1])
            k4 = f(x + h * k3[0], v + h * k3[1])
            if reordered:  # the same sum in another order: another rounding
                x, v = (x + h6 * (k1[0] + k4[0] + 2.0 * (k2[0] + k3[0])),
                        v + h6 * (k1[1] + k4[1] + 2.0 * (k2[1] + k3[1])))
            else:
                x, v = (x + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                        v + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]))
        xs.append(x)
        vs.append(v)
    return np.array(xs), np.array(vs)


def test_oscillator_with_rk4_is_bit_for_bit_contract_1(me_oscillator_fmu):
    result = run(me_oscillator_fmu, 10.0, 0.1, OSC, solver="rk4", rk4_step=0.03)
    x, v = contract_rk4(result["time"], 0.1, 1.0, 0.3, 0.03)
    np.testing.assert_array_equal(result["m.x"], x)
    np.testing.assert_array_equal(result["m.v"], v)
    # the case that must fail: bit for bit means the order of the sum matters
    assert not np.array_equal(result["m.x"], contract_rk4(result["time"], 0.1, 1.0, 0.3, 0.03, reordered=True)[0])


def test_oscillator_rk4_error_scales_as_h4(me_oscillator_fmu):
    errors = []
    for rk4_step in (0.1, 0.05, 0.025, 0.0125):
        result = run(me_oscillator_fmu, 10.0, 0.1, OSC, solver="rk4", rk4_step=rk4_step)
        x, _ = oscillator(result["time"], u=0.8, v0=0.3)
        errors.append(np.abs(result["m.x"] - x).max())
    ratios = [a / b for a, b in zip(errors[:-1], errors[1:])]
    assert errors[0] > 1e-6, errors  # the coarsest step is measurably inexact: the ratios mean something
    assert all(13.0 < r < 19.0 for r in ratios), (errors, ratios)


# ---- stiff ---------------------------------------------------------------------------------------------------------
def rk4_amplification(z):
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def test_stiff_passes_with_cvode(me_stiff_fmu):
    result = run(me_stiff_fmu, 2.0, 0.01, solver="cvode", rtol=1e-8)
    x, v = stiff(result["time"])
    np.testing.assert_allclose(result["m.x"], x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(result["m.v"], v, rtol=0, atol=1e-5)


def test_stiff_with_rk4_at_a_big_step_diverges_as_its_amplification_factor_predicts(me_stiff_fmu):
    """RK4 on x'' + (k+1) x' + k x = 0 is x_n = A R(-h)^n + B R(-k h)^n exactly (R the RK4 amplification factor);
    at h = 1e-3, k = 1e4: R(-10) = 291, far outside the stability region (|R| <= 1)."""
    k, h = 1e4, 1e-3
    result = run(me_stiff_fmu, 0.02, h, solver="rk4", rk4_step=h)
    n = np.arange(len(result))
    b = 1.0 / (1 - k)
    a = 1.0 - b
    predicted = a * rk4_amplification(-h) ** n + b * rk4_amplification(-k * h) ** n
    assert rk4_amplification(-k * h) == pytest.approx(291.0)
    np.testing.assert_allclose(result["m.x"], predicted, rtol=1e-6)
    assert abs(result["m.x"][-1]) > 1e40
    # ten substeps per macro step (h*k = 1): stable and accurate
    fine = run(me_stiff_fmu, 0.02, h, solver="rk4", rk4_step=h / 10)
    np.testing.assert_allclose(fine["m.x"], stiff(fine["time"])[0], rtol=0, atol=1e-6)


# ---- the ME feedthrough FMU between two co-simulation FMUs ---------------------------------------------------------
def test_feedthrough_me_component_between_two_cs_gains(me_feedthrough_fmu, gain_fmu):
    """g1 (CS, y = 3u, u = 0.5) -> me (ME, x' = -x + u, y = 2u + x) -> g2 (CS, y = 2u): me.y reaches g2 in the
    same row (the master orders by me's declared direct feedthrough), and every row follows the closed form."""
    system = System(
        components=(Component("g1", gain_fmu.path, {"k": 3.0}), Component("me", me_feedthrough_fmu.path),
                    Component("g2", gain_fmu.path, {"k": 2.0})),
        connections=(Connection("g1.y", "me.u"), Connection("me.y", "g2.u")),
        signals={"g1.u": Constant(0.5)})
    result = simulate(system, SimulationConfig(stop_time=3.0, step=0.01, solver="cvode", rtol=1e-9))
    t = result["time"]
    x = 1.5 * (1.0 - np.exp(-t))
    np.testing.assert_allclose(result["me.x"], x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(result["me.y"], 2.0 * 1.5 + x, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(result["g2.y"], 2.0 * result["me.y"])


@pytest.mark.parametrize("solver, tolerance", [({"solver": "rk4", "rk4_step": 1e-3}, 1e-9),
                                               ({"solver": "cvode", "rtol": 1e-9}, 1e-5)], ids=["rk4", "cvode"])
def test_an_me_oscillator_driven_by_a_cs_fmu_holds_its_input_over_each_macro_step(me_oscillator_fmu, gain_fmu,
                                                                                  solver, tolerance):
    """g (CS, y = 0.8 u) drives the ME oscillator's force; u steps 0 -> 1 at t = 0.5, a communication point: the
    oscillator runs free until 0.5, then with u = 0.8 from the state it reached (contract 3: inputs set at
    communication points and held), the closed form in two pieces."""
    system = System(components=(Component("g", gain_fmu.path, {"k": 0.8}), Component("m", me_oscillator_fmu.path)),
                    connections=(Connection("g.y", "m.u"),), signals={"g.u": Step(time=0.5, after=1.0)})
    result = simulate(system, SimulationConfig(stop_time=5.0, step=0.01, **solver))
    t = result["time"]
    x1, v1 = oscillator(np.minimum(t, 0.5))
    xa, va = oscillator(np.array(0.5))
    x2, v2 = oscillator(t - 0.5, x0=float(xa), v0=float(va), u=0.8)
    x, v = np.where(t <= 0.5, x1, x2), np.where(t <= 0.5, v1, v2)
    np.testing.assert_allclose(result["m.x"], x, rtol=0, atol=tolerance)
    np.testing.assert_allclose(result["m.v"], v, rtol=0, atol=tolerance * 10)


def test_a_system_file_with_an_me_component_runs_from_the_command_line(me_feedthrough_fmu, gain_fmu, tmp_path):
    """The feedthrough system above as a system file (component interface and experiment solver keys), run by
    `simulate`: the same rows as the Python call, bit for bit with RK4, and the closed form."""
    system_file = tmp_path / "me_system.yaml"
    system_file.write_text(f"""
components:
  g1: {{fmu: {gain_fmu.path}, start: {{k: 3.0}}}}
  me: {{fmu: {me_feedthrough_fmu.path}, interface: model-exchange}}
  g2: {{fmu: {gain_fmu.path}, start: {{k: 2.0}}}}
connections:
  - {{from: g1.y, to: me.u}}
  - {{from: me.y, to: g2.u}}
signals:
  g1.u: {{kind: constant, value: 0.5}}
experiment: {{stop_time: 3.0, step: 0.01, solver: rk4, rk4_step: 0.001}}
""")
    out = tmp_path / "rows.csv"
    done = cli("simulate", system_file, "--out", out)
    assert done.returncode == 0, done.stderr
    table = read_csv(out)
    system = System(
        components=(Component("g1", gain_fmu.path, {"k": 3.0}),
                    Component("me", me_feedthrough_fmu.path, interface="model-exchange"),
                    Component("g2", gain_fmu.path, {"k": 2.0})),
        connections=(Connection("g1.y", "me.u"), Connection("me.y", "g2.u")), signals={"g1.u": Constant(0.5)})
    python = simulate(system, SimulationConfig(stop_time=3.0, step=0.01, solver="rk4", rk4_step=0.001))
    for name in ("me.x", "me.y", "g2.y"):
        np.testing.assert_array_equal(table[name], python[name])
    x = 1.5 * (1.0 - np.exp(-table["time"]))
    np.testing.assert_allclose(table["me.x"], x, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(table["g2.y"], 2.0 * table["me.y"])


# ---- the command line: the same run, and the failures ------------------------------------------------------------
def test_cli_simulate_an_me_only_fmu_equals_the_python_call(me_oscillator_fmu, tmp_path):
    out = tmp_path / "osc.csv"
    done = cli("simulate", me_oscillator_fmu.path, "--stop-time", 10, "--step", 0.05, "--set", "u=0.8",
               "--set", "v0=0.3", "--solver", "cvode", "--rtol", 1e-9, "--out", out)
    assert done.returncode == 0, done.stderr
    table = read_csv(out)
    python = run(me_oscillator_fmu, 10.0, 0.05, OSC, name="Oscillator", solver="cvode", rtol=1e-9)
    np.testing.assert_array_equal(table["Oscillator.x"], python["Oscillator.x"])
    x, _ = oscillator(table["time"], u=0.8, v0=0.3)
    np.testing.assert_allclose(table["Oscillator.x"], x, rtol=0, atol=1e-6)


def test_cli_simulate_an_me_only_fmu_with_fmpys_defaults_is_as_accurate_as_fmpy(me_oscillator_fmu, tmp_path):
    """`simulate X.fmu` with no options, as `fmpy simulate X.fmu`: fmpy's output grid, CVode at the FMU's default
    tolerance (1e-6), and no more than twice fmpy's error against the closed form."""
    out = tmp_path / "osc.csv"
    done = cli("simulate", me_oscillator_fmu.path, "--out", out)
    assert done.returncode == 0, done.stderr
    ours = read_csv(out)
    theirs = simulate_fmu(str(me_oscillator_fmu.path), fmi_type="ModelExchange")
    np.testing.assert_allclose(ours["time"], theirs["time"], rtol=0, atol=1e-12)
    x, _ = oscillator(ours["time"])
    fmpy_error = np.abs(theirs["x"] - x).max()
    assert 0 < fmpy_error < 1e-4
    assert np.abs(ours["Oscillator.x"] - x).max() <= 2.0 * fmpy_error


FAILURES = [  # (fixture, component name, words the line must hold, earliest and latest failure time [s])
    ("me_nan_derivative_fmu", "NanDerivative", ("derivative", "nan"), 0.49, 0.5),
    ("me_nan_event_indicator_fmu", "NanEventIndicator", ("event indicator", "nan"), 0.49, 0.5),
    ("me_no_convergence_fmu", "NoConvergence", ("event iteration", "converge"), 0.5, 0.5),
]


def failure_line(stderr: str, out) -> str:
    """The one line of a failed run that names what failed; the only other line is the note on the rows kept."""
    lines = stderr.strip().splitlines()
    failures = [line for line in lines if line.startswith("phd-cosim simulate: ")]
    notes = [line for line in lines if line not in failures]
    assert len(failures) == 1, stderr
    kept = len(read_csv(out))
    assert notes == [f"{kept} rows recorded before the failure written to {out}"], stderr
    return failures[0]


def failure_time(line: str) -> float:
    found = re.search(r"t = ([-+0-9.eE]+) s", line)
    assert found, line
    return float(found.group(1))


@pytest.mark.parametrize("solver", ["cvode", "rk4", "dopri5"])
@pytest.mark.parametrize("fixture, component, words, earliest, latest", FAILURES, ids=[f[1] for f in FAILURES])
def test_a_failing_me_fmu_exits_1_keeping_its_rows_with_one_line(request, tmp_path, solver, fixture, component,
                                                                  words, earliest, latest):
    fmu = request.getfixturevalue(fixture)
    out = tmp_path / "rows.csv"
    tolerance = ("--rtol", 1e-8) if solver != "rk4" else ()
    done = cli("simulate", fmu.path, "--stop-time", 1.0, "--step", 0.01, "--solver", solver, *tolerance,
               "--out", out)
    assert done.returncode == 1, (done.returncode, done.stderr)
    line = failure_line(done.stderr, out)
    assert component in line and all(w in line.lower() for w in words), line
    assert earliest - 1e-9 <= failure_time(line) <= latest + 0.01, line
    rows = read_csv(out)
    assert 0.48 <= rows["time"][-1] <= 0.5 and len(rows) >= 49, rows["time"][-3:]
    assert np.all(np.isfinite(rows[f"{component}.x"]))
    if component != "NoConvergence":
        np.testing.assert_allclose(rows[f"{component}.x"], np.exp(-rows["time"]), rtol=0, atol=1e-5)
    else:
        np.testing.assert_allclose(rows[f"{component}.x"], rows["time"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("solver, latest", [("cvode", 1.0), ("rk4", 1.1), ("dopri5", 1.01)])
def test_a_finite_time_blow_up_exits_1_at_its_time(me_blow_up_fmu, tmp_path, solver, latest):
    """x' = x^2, x(0) = 1 blows up at t = 1: CVode cannot take a step there, dopri5 meets an infinite derivative
    in a stage just past it; RK4's discrete solution overflows within a few steps of it (a NaN or infinite state
    or derivative)."""
    out = tmp_path / "rows.csv"
    tolerance = ("--rtol", 1e-8) if solver != "rk4" else ()
    done = cli("simulate", me_blow_up_fmu.path, "--stop-time", 2.0, "--step", 0.01, "--solver", solver,
               *tolerance, "--out", out)
    assert done.returncode == 1, (done.returncode, done.stderr)
    line = failure_line(done.stderr, out)
    assert "BlowUp" in line, line
    assert 0.9 <= failure_time(line) <= latest, line
    rows = read_csv(out)
    assert 0.9 <= rows["time"][-1] < latest
    early = rows["time"] <= 0.9
    np.testing.assert_allclose(rows["BlowUp.x"][early], 1.0 / (1.0 - rows["time"][early]), rtol=1e-4)
