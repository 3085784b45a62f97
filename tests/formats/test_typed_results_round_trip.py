"""Result files keep their columns' types and names: a CSV writes Integers as `9`, Booleans as fmpy does (`True`),
Reals in round-trip text, quotes names holding `,` `"` or line breaks as the csv module does, and reads back the
same structured array (dtypes and bits); an .npz too. Downstream readers (sweep metrics, expressions) compute on
Integer and Boolean columns as numbers."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from cosim.formats.results import read_csv, read_npz, write_csv, write_npz

HOSTILE = ("plain.y", "a,b", 'say "hi"', "line\nbreak", "cr\rreturn", "ünï cödé", " lead space", "semi;colon")


def table(names=HOSTILE) -> np.ndarray:
    """Columns cycling through float64, int32, bool with values at the edges of each type."""
    kinds = [np.float64, np.int32, np.bool_]
    dtype = [("time", np.float64)] + [(n, kinds[k % 3]) for k, n in enumerate(names)]
    r = np.zeros(6, dtype=dtype)
    r["time"] = [0.0, 0.1, 0.2, 0.30000000000000004, 1e-300, 5e-324]
    floats = [9.0, -0.0, np.nan, np.inf, -np.inf, 1.0000000000000002]
    ints = [9, -7, 0, 2 ** 31 - 1, -(2 ** 31), 1]
    bools = [True, False, True, True, False, False]
    for k, n in enumerate(names):
        r[n] = (floats, ints, bools)[k % 3]
    return r


def test_csv_round_trips_types_values_and_hostile_names(tmp_path):
    original = table()
    path = write_csv(original, tmp_path / "r.csv")
    back = read_csv(path)
    assert back.dtype == original.dtype  # names and types
    assert back.tobytes() == original.tobytes()  # every bit, -0.0, nan, inf and the int32 limits included


def test_the_csv_text_is_fmpys_for_integers_and_booleans_and_parses_with_the_csv_module(tmp_path):
    original = table()
    path = write_csv(original, tmp_path / "r.csv")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", *HOSTILE]  # the header parses back to the names
    assert rows[1][:4] == ["0.0", "9.0", "9", "True"] and rows[2][:4] == ["0.1", "-0.0", "-7", "False"]
    assert rows[4][2] == "2147483647" and rows[5][2] == "-2147483648"
    assert path.read_text().splitlines()[0].startswith('time,plain.y,"a,b","say ""hi""","line')


def test_a_real_column_of_whole_numbers_stays_real_and_text_from_others_is_typed_by_its_cells(tmp_path):
    """9.0 is written `9.0`, so it reads back float64; a CSV someone wrote with `9` reads int32, `True` bool, a
    column mixing `1` and `1.5` float64, integers beyond 32 bits float64, and `time` is always float64."""
    whole = np.zeros(3, dtype=[("time", np.float64), ("a.y", np.float64)])
    whole["a.y"] = [1.0, 2.0, 3.0]
    assert read_csv(write_csv(whole, tmp_path / "w.csv")).dtype["a.y"] == np.float64
    other = tmp_path / "other.csv"
    other.write_text("time,n,b,mixed,huge\n0,1,True,1,2147483648\n1,2,False,1.5,0\n")
    r = read_csv(other)
    assert [str(r.dtype[k]) for k in range(5)] == ["float64", "int32", "bool", "float64", "float64"]
    assert r["n"].tolist() == [1, 2] and r["b"].tolist() == [True, False] and r["huge"][0] == 2 ** 31


def test_a_table_without_rows_or_with_only_time_round_trips(tmp_path):
    empty = table()[:0]
    back = read_csv(write_csv(empty, tmp_path / "e.csv"))
    assert back.dtype.names == empty.dtype.names and len(back) == 0  # no cells: the columns read float64
    only_time = np.zeros(3, dtype=[("time", np.float64)])
    only_time["time"] = [0.0, 0.5, 1.0]
    assert read_csv(write_csv(only_time, tmp_path / "t.csv")).tobytes() == only_time.tobytes()


@pytest.mark.parametrize("text,message", [
    ("time,a\n0.0,1.0,2.0\n", "line 2 has 3 cells, the header 2"),
    ("time,a,a\n0.0,1,2\n", "names the column 'a' twice"),
    ("x,a\n0.0,1\n", "the first column must be 'time'"),
    ("time,a\n0.0,one\n", "column 'a': 'one' is not a number"),
])
def test_a_csv_that_does_not_fit_is_refused_naming_the_file(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as caught:
        read_csv(path)
    assert str(path) in str(caught.value)


def test_npz_round_trips_types_values_and_hostile_names(tmp_path):
    original = table()
    result, metadata = read_npz(write_npz(original, tmp_path / "r.npz", {"units": {"a,b": "s"}}))
    assert result.dtype == original.dtype and result.tobytes() == original.tobytes()
    assert metadata == {"units": {"a,b": "s"}}


def test_sweep_expressions_and_metrics_compute_on_integer_and_boolean_columns():
    from cosim.sweep.expressions import evaluate, parse_expression
    from cosim.sweep.metrics import compute_metrics

    r = np.zeros(4, dtype=[("time", np.float64), ("a.n", np.int32), ("a.on", np.bool_), ("a.q", np.float64)])
    r["time"], r["a.n"], r["a.on"] = [0.0, 1.0, 2.0, 3.0], [2 ** 31 - 1] * 4, [False, True, True, False]
    # as int32 the square would wrap around; as numbers it does not
    assert evaluate(parse_expression("max(a.n * a.n)"), r) == float(2 ** 31 - 1) ** 2
    assert evaluate(parse_expression("mean(-a.on)"), r) == -0.5  # numpy refuses `-` on a bool array
    metrics = compute_metrics(r, ["max_abs_torque", "final_error"], {"response": "a.on", "torque": "a.n"},
                              target=1.0, step_time=0.0, settle={"band": 0.02, "window": 1.0})
    assert metrics == {"max_abs_torque": float(2 ** 31 - 1), "final_error": 1.0}
