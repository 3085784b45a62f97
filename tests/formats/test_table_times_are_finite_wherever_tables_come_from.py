"""A table's times are finite numbers however the table is made (a signals file, a CSV, --input, the Python API):
NaN compares false with everything, so 'times must not decrease' alone let `[nan, 1]` through."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.master.signals import Table


@pytest.mark.parametrize("times", [(math.nan, 1.0), (0.0, math.inf), (0.0, -math.inf), (0.0, "1"), (0.0, None),
                                   (True, 1.0)])
def test_a_time_that_is_not_a_finite_number_is_refused(times):
    with pytest.raises(ValueError, match="times must be finite numbers"):
        Table(times, (1.0, 2.0))


def test_finite_times_of_any_numeric_type_make_a_table_that_holds_and_interpolates():
    held = Table((0, np.float32(1.0), np.int64(2)), (1.0, 2.0, 4.0))
    assert (held(0.5), held(1.0), held(3.0)) == (1.0, 2.0, 4.0)
    linear = Table((0.0, 2.0), (0.0, 4.0), "linear")
    assert linear(0.5) == 1.0  # 4 * 0.5 / 2
