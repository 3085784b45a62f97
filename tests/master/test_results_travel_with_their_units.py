"""A result keeps its units, discrete columns and events when pickled (process pools, dask, a notebook's cache),
as it keeps them in its views."""
import pickle

import numpy as np

from cosim.master.execution import SimulationResult


def _result() -> SimulationResult:
    rows = np.zeros(4, dtype=[("time", np.float64), ("plant.q", np.float64), ("stair.counter", np.int32)])
    rows["time"], rows["plant.q"], rows["stair.counter"] = [0, 1, 2, 3], [0.0, 0.5, 0.25, 0.125], [0, 1, 2, 3]
    result = rows.view(SimulationResult)
    result.units, result.discrete, result.events = {"time": "s", "plant.q": "rad"}, ("stair.counter",), [(1.0, "x")]
    return result


def test_a_pickled_result_keeps_values_types_units_discrete_and_events():
    result = _result()
    back = pickle.loads(pickle.dumps(result))
    assert type(back) is SimulationResult and back.dtype == result.dtype and back.tobytes() == result.tobytes()
    assert (back.units, back.discrete, back.events) == (result.units, result.discrete, result.events)


def test_a_pickled_column_and_row_slice_keep_the_units():
    result = _result()
    assert pickle.loads(pickle.dumps(result["plant.q"])).units == {"time": "s", "plant.q": "rad"}
    assert pickle.loads(pickle.dumps(result[1:3])).discrete == ("stair.counter",)


def test_a_plain_array_has_no_units_to_lose():
    """The must-fail side: numpy's np.copy (subok=False) returns a plain array, which has no `units`."""
    assert not hasattr(np.copy(_result()), "units")
