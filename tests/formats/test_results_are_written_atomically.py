"""Result files appear complete or not at all: a failure while writing leaves no file under the final name and
keeps an earlier complete file intact."""
import numpy as np
import pytest

from cosim.platform.tool_files import atomic_path
from cosim.formats.results import read_csv, write_csv


def table(n):
    return np.array([(i * 0.001, np.sin(i)) for i in range(n)], dtype=[("time", "f8"), ("a.y", "f8")])


def test_a_crash_while_writing_leaves_the_old_file_and_no_part(tmp_path):
    path = tmp_path / "r.csv"
    write_csv(table(10), path)
    with pytest.raises(RuntimeError):
        with atomic_path(path) as temporary:
            temporary.write_text("time,a.y\n0.0,")  # truncated ...
            raise RuntimeError("killed while writing")
    assert np.array_equal(read_csv(path)["a.y"], table(10)["a.y"])
    assert [p.name for p in tmp_path.iterdir()] == ["r.csv"]


def test_a_crash_before_the_first_write_leaves_nothing(tmp_path, monkeypatch):
    path = tmp_path / "new.csv"

    class Exploding(np.ndarray):
        def tolist(self):
            raise MemoryError("out of memory half way")

    with pytest.raises(MemoryError):
        write_csv(table(5).view(Exploding), path)
    assert list(tmp_path.iterdir()) == []
