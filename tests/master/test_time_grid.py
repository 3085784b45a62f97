"""cosim.master.time_grid: each t_n is the float nearest to start + n*step in the decimals the user wrote."""
from fractions import Fraction

import pytest

from cosim.master.time_grid import TimeGrid, whole_multiple


@pytest.mark.parametrize("start,step", [(0.0, 0.1), (0.0, 1e-3), (0.25, 0.1), (1.7, 0.02), (-0.3, 0.05), (0.0, 2**-10)])
def test_each_time_is_the_float_nearest_to_the_exact_decimal(start, step):
    grid = TimeGrid(start, step)
    s, h = Fraction(repr(start)), Fraction(repr(step))
    for n in list(range(2000)) + [10**6, 10**9 + 7]:
        assert grid(n) == float(s + n * h), n  # float(Fraction) is correctly rounded, independent of the grid code


def test_a_tenth_second_grid_prints_as_its_decimals():
    grid = TimeGrid(0.0, 0.1)
    assert [repr(grid(n)) for n in range(1, 8)] == ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]
    assert all(repr(grid(n)) == repr(round(grid(n), 12)) for n in range(100000))
    assert 3 * 0.1 != grid(3)  # the naive product is what this replaces


def test_decimal_text_and_float_give_the_same_grid():
    assert [TimeGrid("0.1", "0.01")(n) for n in range(500)] == [TimeGrid(0.1, 0.01)(n) for n in range(500)]


def test_steps_and_multiples_are_exact():
    assert TimeGrid(0.0, 0.1).steps_to(1.0) == 10
    assert TimeGrid(0.0, 0.1).steps_to(1.05) == Fraction(21, 2)
    assert whole_multiple(0.3, 0.1) == 3 and whole_multiple(0.25, 0.1) is None and whole_multiple(0.05, 0.1) is None


def test_a_step_that_is_not_positive_is_refused():
    with pytest.raises(ValueError, match="step = 0.0"):
        TimeGrid(0.0, 0.0)
