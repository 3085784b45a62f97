"""A table signal picks, between rows and at a row's own time, the row fmpy's Input.interpolate picks: during the
steps (after_event=True) a repeated time's last row, except at or before the first time (its first row); at
initialization (value_before, after_event=False) the value just before. Held ('hold', fmpy's discrete inputs)
and linear alike, on a grid (signal_on_grid) as in scalar calls."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy.simulation import Input

from cosim.master.signal_arrays import signal_on_grid
from cosim.master.signals import Table, value_before

TIMES = (0.0, 0.0, 0.25, 0.5, 0.5, 0.5, 0.75, 1.0)
VALUES = (1.0, 9.0, 5.0, -3.0, 7.0, 2.0, 4.0, 6.0)
PROBES = sorted({0.0, 0.1, 0.25, 0.3, 0.5, 0.6, 0.75, 0.9, 1.0, 1.5, -0.5, *np.linspace(0.0, 1.25, 21).tolist()})


def fmpy_value(t: float, interpolation: str, after_event: bool) -> float:
    v, _ = Input.interpolate(time=t, t=np.array(TIMES), table=np.array([VALUES]),
                             discrete=interpolation == "hold", after_event=after_event)
    return float(v[0])


@pytest.mark.parametrize("interpolation", ("hold", "linear"))
def test_steps_take_fmpys_rows(interpolation):
    table = Table(TIMES, VALUES, interpolation)
    expected = [fmpy_value(t, interpolation, after_event=True) for t in PROBES]
    assert [table(t) for t in PROBES] == expected
    assert signal_on_grid(table, np.array(PROBES)).tolist() == expected
    assert table(0.0) == 1.0 and table(0.1) != 1.0  # the first row only at the first time: not a vacuous check


@pytest.mark.parametrize("interpolation", ("hold", "linear"))
def test_initialization_takes_the_value_before(interpolation):
    table = Table(TIMES, VALUES, interpolation)
    assert [value_before(table, t) for t in PROBES] == [fmpy_value(t, interpolation, False) for t in PROBES]
    assert value_before(table, 0.5) != table(0.5)  # a jump at t0: before and after differ
