"""The compiled loop evaluates each signal on a whole chunk of the grid at once (cosim.master.signal_arrays): the values
equal, bit for bit, those of calling the signal at each grid time as the Python loop does, for every kind of
data signal, switching instants on and next to grid points, and any Python callable."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.master.signal_arrays import signal_on_grid
from cosim.master.signals import EPS, Chirp, Constant, FromCallable, Ramp, Sine, Step, Table


def grid(n: int = 4001, step: float = 1e-3, start: float = 0.0) -> np.ndarray:
    return start + np.arange(n) * step  # not exactly the tool's grid; any float64 times must agree


def scalar_calls(signal, times: np.ndarray) -> np.ndarray:
    return np.array([signal(t) for t in times.tolist()], dtype=np.float64)


def random_signals(rng) -> list:
    u = lambda a, b: float(rng.uniform(a, b))  # noqa: E731
    on_grid = float(rng.integers(0, 4000)) * 1e-3  # switching exactly at, or within EPS of, a grid time
    near = on_grid * (1 - 0.5 * EPS) if rng.random() < 0.5 else on_grid + 0.3 * EPS
    times = tuple(sorted(rng.choice(np.arange(4000) * 1e-3, 6)))
    return [Constant(u(-5, 5)), Constant(3), Step(on_grid, u(-2, 2), u(-2, 2)), Step(near, 1),
            Ramp(u(-3, 3), on_grid, u(-1, 1), u(0.1, 2)), Ramp(u(-3, 3), near), Ramp(2, 0.0, 0.0),
            Sine(u(0.1, 3), u(0.1, 300), u(-3, 3), u(-1, 1), on_grid), Sine(1, 20, start_time=near),
            Chirp(u(0.1, 3), u(0.1, 10), u(10, 500), u(0.5, 3), on_grid),
            Chirp(u(0.1, 3), u(0.1, 10), u(10, 500), u(0.5, 3), near, "exponential"),
            Chirp(1.0, 5.0, 5.0, 1.0, 0.0, "exponential"),
            Table(times, tuple(rng.uniform(-1, 1, 6)), "hold"), Table(times, tuple(rng.uniform(-1, 1, 6)), "linear"),
            Table((times[0], times[0], times[1]), (1, 2, 3), "linear"), Table((0.5,), (7,), "linear")]


@pytest.mark.parametrize("seed", range(40))
def test_every_data_signal_on_a_grid_equals_its_scalar_calls_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    times = grid(start=float(rng.choice([0.0, -0.5, 1e3])))
    for signal in random_signals(rng):
        vector = signal_on_grid(signal, times)
        assert vector.dtype == np.float64 and vector.shape == times.shape
        assert vector.tobytes() == scalar_calls(signal, times).tobytes(), signal


def test_signals_switch_within_the_chunk_so_the_check_is_not_vacuous():
    times = grid()
    for signal in (Step(1.0, 2.0), Ramp(1.0, 0.5, 0.0, 1.0), Sine(1.0, 3.0, start_time=0.2), Chirp(1, 1, 50, 2, 1),
                   Table((0.5, 1.5), (1.0, -1.0), "linear")):
        assert len(np.unique(signal_on_grid(signal, times))) > 1, signal
    instant = times[1000] * (1 + 0.5 * EPS)  # just after a grid point: the signal snaps back onto it
    naive = np.where(times >= instant, 2.0, 0.0)  # a form without the snap is caught
    assert naive.tobytes() != scalar_calls(Step(instant, 2.0), times).tobytes()
    assert signal_on_grid(Step(instant, 2.0), times)[1000] == 2.0 and naive[1000] == 0.0


def test_a_python_callable_is_called_once_per_time():
    calls = []

    def f(t):
        calls.append(t)
        return t * t

    times = grid(50)
    values = signal_on_grid(FromCallable(f), times)
    assert calls == times.tolist() and values.tobytes() == (times * times).tobytes()
    assert signal_on_grid(lambda t: 1, times[:3]).tolist() == [1.0, 1.0, 1.0]
    assert signal_on_grid(Step(0.0, 1.0), times[:0]).shape == (0,)
