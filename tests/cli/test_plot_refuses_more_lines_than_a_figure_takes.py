"""plot draws at most MAX_LINES (200) lines in one figure; more is one line naming the count and the way to choose
(VAR patterns), exit 2, told from a CSV's header before any row is read."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def cli(*args) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], env=env, capture_output=True,
                          text=True, timeout=120)


def _csv(path: Path, columns: int, rows: str = "0.0,{}\n1.0,{}\n") -> Path:
    names = [f"c.v{i}" for i in range(columns)]
    path.write_text("time," + ",".join(names) + "\n" + rows.format(",".join(["1.0"] * columns),
                                                                    ",".join(["2.0"] * columns)))
    return path


def test_201_lines_are_refused_from_the_header_alone(tmp_path: Path):
    wide = _csv(tmp_path / "wide.csv", 201, rows="not,a,row\n")  # a row would be refused if it were read
    done = cli("plot", wide, "--out", tmp_path / "f.png")
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "201 lines to draw" in done.stderr and "at most 200" in done.stderr
    assert "VAR patterns" in done.stderr and not (tmp_path / "f.png").exists()


def test_200_lines_and_a_selection_of_a_wide_result_are_drawn(tmp_path: Path):
    done = cli("plot", _csv(tmp_path / "two_hundred.csv", 200), "--out", tmp_path / "a.png")
    assert done.returncode == 0, done.stderr
    wide = _csv(tmp_path / "wide.csv", 1000)
    done = cli("plot", wide, "c.v1?", "--out", tmp_path / "b.png")  # v10..v19: 10 lines of 1000 columns
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "a.png").stat().st_size > 0 and (tmp_path / "b.png").stat().st_size > 0
    done = cli("plot", wide, "c.v*", "--out", tmp_path / "c.png")  # a pattern that selects them all: refused
    assert done.returncode == 2 and "1000 lines to draw" in done.stderr


def test_plot_result_refuses_too_many_lines_for_an_npz_too():
    import numpy as np
    import pytest

    from cosim.formats.plotting import MAX_LINES, plot_result

    result = np.zeros(2, dtype=[("time", "f8")] + [(f"c.v{i}", "f8") for i in range(MAX_LINES + 1)])
    with pytest.raises(ValueError, match=f"{MAX_LINES + 1} lines to draw"):
        plot_result(result, {}, None)
