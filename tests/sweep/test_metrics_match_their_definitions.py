"""A sweep's metrics (cosim.sweep.metrics.compute_metrics) against a plain reference written here from their
definitions (README "Sweeps and design maps", METRICS), sample by sample in Python floats, bit for bit, on many
generated records (steps, ramps, constants, noise, NaN, inf, target == start, steps at t = 0, before the first
sample and inside the record); and against closed forms on fine grids (second-order step response, integrals)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import cosim.sweep.metrics as sweep_metrics
from cosim.sweep.metrics import METRICS, compute_metrics

OBSERVE = {"response": "p.q", "torque": "c.tau", "actuator_torque": "p.tau_act", "velocity": "p.qd"}
COLUMNS = ("time", "p.q", "c.tau", "p.tau_act", "p.qd")
BAND = 0.02  # settling band of settling_time_s, of the step size


def record_of(t, q, tau, tau_act, qd) -> np.ndarray:
    """A structured record as the master makes it (one float64 field per variable, interleaved)."""
    record = np.zeros(len(t), dtype=[(name, np.float64) for name in COLUMNS])
    for name, values in zip(COLUMNS, (t, q, tau, tau_act, qd)):
        record[name] = values
    return record


def reference(record: np.ndarray, target: float, step_time: float, band: float, window: float) -> dict:
    """Every metric from its definition, one sample at a time in Python floats."""
    t, q = [float(v) for v in record["time"]], [float(v) for v in record["p.q"]]
    target, step_time = float(target), float(step_time)  # Python floats throughout (no numpy scalar)
    values = {}
    after = [i for i in range(len(t)) if t[i] >= step_time]
    times = [t[i] - step_time for i in after]  # from the step
    start = q[after[0]]
    if target == start:
        values.update(overshoot_pct=math.nan, peak_time_s=math.nan, settling_time_s=math.nan,
                      damped_frequency=math.nan)
    else:
        x = [(q[i] - start) / (target - start) for i in after]  # 0 at the start, 1 at the target
        peak = next((k for k, v in enumerate(x) if math.isnan(v)), None)  # a NaN is the maximum, as in numpy
        if peak is None:
            peak = max(range(len(x)), key=lambda k: (x[k], -k))  # the first of the largest
        values["overshoot_pct"] = 100.0 * (x[peak] - 1.0)
        values["peak_time_s"] = times[peak]
        error = [v - 1.0 for v in x]
        outside = [k for k, e in enumerate(error) if abs(e) > BAND]
        if not outside:
            values["settling_time_s"] = times[0]
        elif outside[-1] == len(x) - 1:
            values["settling_time_s"] = math.nan
        else:
            values["settling_time_s"] = times[outside[-1] + 1]
        crossings = [times[k] - error[k] * (times[k + 1] - times[k]) / (error[k + 1] - error[k])
                     for k in range(len(x) - 1) if (error[k] > 0 > error[k + 1]) or (error[k] < 0 < error[k + 1])]
        if len(crossings) < 2:
            values["damped_frequency"] = math.nan
        else:
            gap = crossings[1] - crossings[0]
            values["damped_frequency"] = math.pi / gap if gap != 0.0 else math.inf
    tail = [abs(q[i] - target) for i in range(len(t)) if t[i] >= t[-1] - window]
    values["stable"] = 1.0 if all(math.isfinite(e) and e <= band * abs(target) for e in tail) else 0.0
    tau = [abs(float(v)) for v in record["c.tau"]]
    values["max_abs_torque"] = math.nan if any(math.isnan(v) for v in tau) else max(tau)
    power = [abs(float(a) * float(v)) for a, v in zip(record["p.tau_act"], record["p.qd"])]
    trapezoids = [0.5 * (power[i + 1] + power[i]) * (t[i + 1] - t[i]) for i in range(len(t) - 1)]
    values["energy_J"] = float(np.sum(np.array(trapezoids)))  # numpy's summation order, as the definition's np.sum
    values["final_error"] = abs(q[-1] - target)
    return values


def same(a: float, b: float) -> bool:
    """Bit for bit (the sign of a zero too); any NaN equals any NaN."""
    return (math.isnan(a) and math.isnan(b)) or np.float64(a).tobytes() == np.float64(b).tobytes()


def test_same_tells_a_last_bit_apart():  # the comparison below would pass vacuously if it could not
    assert not same(1.0, float(np.nextafter(1.0, 2.0))) and not same(0.0, -0.0) and not same(math.nan, 1.0)
    assert same(math.nan, -math.nan) and same(math.inf, math.inf)


SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324])
FINITE = st.floats(-1e3, 1e3, allow_nan=False)


@st.composite
def runs(draw):
    """(record, target, step_time, band, window): a record of 2-80 samples on an increasing time grid."""
    n = draw(st.integers(2, 80))
    dt = draw(st.sampled_from([1e-3, 0.01, 0.1, 0.37]))
    t = np.arange(n) * dt + draw(st.sampled_from([0.0, 0.0, 0.5]))
    target = draw(st.one_of(FINITE, st.sampled_from([1.0, 0.0, -1.0])))
    shape = draw(st.sampled_from(["step", "ramp", "constant", "noisy", "any"]))
    if shape == "step":
        zeta, wn = draw(st.floats(0.05, 1.5)), draw(st.floats(1.0, 200.0))
        s = t - t[0]
        q = target * (1 - np.exp(-zeta * wn * s) * np.cos(wn * math.sqrt(abs(1 - zeta ** 2)) * s))
    elif shape == "ramp":
        q = draw(FINITE) + draw(FINITE) * t
    elif shape == "constant":
        q = np.full(n, draw(st.one_of(FINITE, st.just(target))))
    elif shape == "noisy":
        q = target + draw(st.floats(1e-6, 0.5)) * np.random.default_rng(draw(st.integers(0, 99))).standard_normal(n)
    else:
        q = np.array(draw(st.lists(st.one_of(FINITE, SPECIAL), min_size=n, max_size=n)))
    q = np.array(q, dtype=np.float64)
    for _ in range(draw(st.integers(0, 3))):  # a few special values anywhere
        q[draw(st.integers(0, n - 1))] = draw(SPECIAL)
    columns = [np.array(draw(st.lists(st.one_of(FINITE, SPECIAL), min_size=n, max_size=n))) for _ in range(3)]
    step_time = draw(st.one_of(st.just(0.0), st.just(float(t[0])), st.sampled_from(list(t)),
                               st.floats(float(t[0]) - 1.0, float(t[-1]))))
    if draw(st.booleans()):
        target = float(q[t >= step_time][0])  # a step of size 0: no step metric exists
    band, window = draw(st.sampled_from([0.02, 0.05, 0.5])), draw(st.sampled_from([0.0, 0.2, 1.0, 100.0]))
    return record_of(t, q, *columns), target, step_time, band, window


@pytest.fixture(params=["numpy", "compiled"])
def form(request, monkeypatch):
    """Each test runs on both forms: numpy's, and the compiled one pass (cosim.sweep.metrics_kernel) that sweeps
    use where numba is loaded."""
    monkeypatch.setattr(sweep_metrics, "use_kernel", request.param == "compiled")
    if request.param == "compiled":
        pytest.importorskip("numba")
        assert sweep_metrics._kernel() is not None
    return request.param


def check(record, target, step_time, band, window, metrics=tuple(METRICS)):
    expected = reference(record, target, step_time, band, window)
    got = compute_metrics(record, list(metrics), OBSERVE, target, step_time, {"band": band, "window": window})
    assert list(got) == list(metrics)
    wrong = {name: (got[name], expected[name]) for name in metrics if not same(got[name], expected[name])}
    assert not wrong, wrong


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(runs())
@example((record_of([0.0, 0.1, 0.2], [0.0, 1.0, 1.0], [1.0, -2.0, 0.5], [1.0, 1.0, 1.0], [0.0, 1.0, 2.0]), 1.0, 0.0,
          0.05, 0.1))
@example((record_of([0.0, 0.1, 0.2], [0.0, math.nan, 1.0], [math.nan, 1.0, 1.0], [math.inf, 0.0, 1.0],
                    [0.0, 1.0, 2.0]), 1.0, 0.05, 0.05, 0.1))  # NaN response after the step, inf * 0 power
@example((record_of([0.0, 1.0, 2.0, 3.0], [0.0, 2.0, -1e-300, 2.0], [0.0] * 4, [0.0] * 4, [0.0] * 4), 1.0, 0.0,
          0.05, 0.1))  # two crossings interpolated to the same time: an infinite damped frequency
@example((record_of([0.0, 0.1, 0.2, 0.3], [0.0, 1.02005, 1.0, 1.0], [0.0] * 4, [0.0] * 4, [0.0] * 4), 1.0, 0.0,
          0.05, 0.1))  # 2.005 % off the target: outside the 2 % settling band
@example((record_of([0.0, 0.1, 0.2], [0.0, 1.0, 2.0], [0.0] * 3, [0.0] * 3, [0.0] * 3), math.inf, 0.0, 0.05, 1.0))
# an infinite target: |q - target| is inf, not within an infinite band (not stable)
def test_every_metric_is_its_definition_bit_for_bit(form, run):
    check(*run)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(runs(), st.lists(st.sampled_from(list(METRICS)), min_size=1, max_size=4, unique=True))
def test_any_subset_of_metrics_gives_the_same_values(form, run, metrics):
    check(*run, metrics=metrics)


def test_the_definition_would_catch_a_changed_sum_order(form):
    """The energy's np.sum is pairwise: summed left to right it differs in the last bits on this record, so the
    bitwise comparison above checks the order, not just the value."""
    t = np.arange(1001) * 1e-3
    rng = np.random.default_rng(3)
    record = record_of(t, t, t, rng.standard_normal(1001), rng.standard_normal(1001))
    energy = compute_metrics(record, ["energy_J"], OBSERVE, 1.0, 0.0, {"band": 0.05, "window": 0.2})["energy_J"]
    power = np.abs(record["p.tau_act"] * record["p.qd"])
    left_to_right = 0.0
    for term in 0.5 * (power[1:] + power[:-1]) * np.diff(t):
        left_to_right += float(term)
    assert energy == pytest.approx(left_to_right, rel=1e-12) and not same(energy, left_to_right)


@pytest.mark.parametrize("zeta,wn,step_time", [(0.2, 4.0, 0.0), (0.4, 12.0, 0.3), (0.6, 1.8, 1.0)])
def test_the_second_order_step_response_gives_its_closed_forms(form, zeta, wn, step_time):
    """x(s) = 1 - exp(-zeta wn s) (cos wd s + zeta wn / wd sin wd s) from 0.3 to 2.3 at `step_time`: overshoot
    100 exp(-zeta pi / sqrt(1 - zeta^2)) % (to 1e-6 %), peak at pi / wd and the damped frequency wd (to dt)."""
    dt = 1e-5
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.arange(0, step_time + 12.0 / (zeta * wn), dt)
    s = np.clip(t - step_time, 0.0, None)
    x = 1 - np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta * wn / wd * np.sin(wd * s))
    zeros = np.zeros_like(t)
    record = record_of(t, 0.3 + 2.0 * x, zeros, zeros, zeros)
    m = compute_metrics(record, ["overshoot_pct", "peak_time_s", "damped_frequency", "settling_time_s", "stable"],
                        OBSERVE, 2.3, step_time, {"band": 0.02, "window": 1.0})
    assert m["overshoot_pct"] == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)), abs=1e-6)
    assert m["peak_time_s"] == pytest.approx(math.pi / wd, abs=2 * dt)
    assert m["damped_frequency"] == pytest.approx(wd, rel=1e-5)
    # the envelope exp(-zeta wn s) / sqrt(1 - zeta^2) bounds |x - 1|: settled by the time it is 2 %
    assert 0 < m["settling_time_s"] <= math.log(1 / (0.02 * math.sqrt(1 - zeta ** 2))) / (zeta * wn) + dt
    assert m["stable"] == 1.0


def test_energy_and_peak_torque_of_closed_forms(form):
    """torque sin(t) on velocity cos(t) over [0, pi]: work of |sin t cos t| = 1 (trapezoids: to dt^2), peak 1."""
    t = np.linspace(0.0, math.pi, 100_001)
    record = record_of(t, np.ones_like(t), np.sin(t), np.sin(t), np.cos(t))
    m = compute_metrics(record, ["energy_J", "max_abs_torque", "final_error"], OBSERVE, 1.0, 0.0,
                        {"band": 0.05, "window": 0.2})
    assert m["energy_J"] == pytest.approx(1.0, abs=(t[1] - t[0]) ** 2) and m["max_abs_torque"] == 1.0
    assert m["final_error"] == 0.0


def test_a_ringing_response_is_not_stable_and_never_settles(form):
    t = np.linspace(0, 10, 1001)
    record = record_of(t, 1 - np.cos(2 * t), t, t, t)
    m = compute_metrics(record, ["stable", "settling_time_s", "damped_frequency"], OBSERVE, 1.0, 0.0,
                        {"band": 0.05, "window": 1.0})
    assert m["stable"] == 0.0 and math.isnan(m["settling_time_s"])
    assert m["damped_frequency"] == pytest.approx(2.0, rel=1e-4)  # crossings pi / 2 apart


def test_the_compiled_form_is_used_only_where_numba_is_loaded(monkeypatch):
    """By default (use_kernel None) a process that never imported numba computes with numpy and does not import
    it for its metrics (a short run would pay numba's start-up for a few microseconds of work)."""
    import subprocess
    import sys

    code = ("import sys, numpy as np; import cosim.sweep.metrics as m; r = np.zeros(3, dtype=[('time', float), "
            "('q', float)]); r['time'] = [0, 1, 2]; m.compute_metrics(r, ['stable', 'overshoot_pct'], "
            "{'response': 'q'}, 1.0, 0.0, {'band': 0.1, 'window': 1.0}); print('numba' in sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.stdout.strip() == "False", run.stderr
    pytest.importorskip("numba")
    monkeypatch.setattr(sweep_metrics, "use_kernel", None)
    assert sweep_metrics._kernel() is not None  # numba is loaded in this process (the test imported it)


def test_odd_records_fail_alike_in_both_forms(form):
    """No sample at or after the step, or an empty settling window: the numpy forms' errors, in both forms."""
    record = record_of([0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(IndexError):
        compute_metrics(record, ["overshoot_pct"], OBSERVE, 1.0, 5.0, {"band": 0.1, "window": 1.0})
    with pytest.raises(ValueError):
        compute_metrics(record, ["stable"], OBSERVE, 1.0, 0.0, {"band": 0.1, "window": -1.0})


def test_integer_and_boolean_columns_are_read_as_numbers(form):
    """An Integer response and torque, a Boolean velocity: converted to float64 (no wrap-around), in both forms."""
    n = 50
    t = np.arange(n) * 0.01
    record = np.zeros(n, dtype=[("time", float), ("p.q", np.int32), ("c.tau", np.int32), ("p.tau_act", float),
                                ("p.qd", bool)])
    record["p.q"] = np.minimum(np.arange(n) * 7, 200)
    record["c.tau"] = [2 ** 31 - 1 if k == 7 else -(2 ** 31) if k == 9 else k for k in range(n)]
    record["time"], record["p.tau_act"], record["p.qd"] = t, np.sin(t), np.arange(n) % 3 == 0
    floats = record_of(t, record["p.q"].astype(float), record["c.tau"].astype(float), record["p.tau_act"],
                       record["p.qd"].astype(float))
    settle = {"band": 0.05, "window": 0.1}
    got = compute_metrics(record, list(METRICS), OBSERVE, 200.0, 0.0, settle)
    expected = reference(floats, 200.0, 0.0, 0.05, 0.1)
    assert got["max_abs_torque"] == 2.0 ** 31 and got["stable"] == 1.0
    assert all(same(got[name], expected[name]) for name in METRICS), (got, expected)
