"""docs/python.md is a notebook that runs: its ```python cells run in order in one namespace (a fresh interpreter,
in a temporary folder laid out like the repository), and each prints exactly the ```text box that follows it."""
from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.support.cli_run import make_project

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "python.md"
FENCE = re.compile(r"^```(?P<lang>\w*)\n(?P<body>.*?)\n```$", re.S | re.M)

DRIVER = '''
import contextlib, io, json, sys, traceback
cells, printed = json.load(open(sys.argv[1])), []
namespace = {"__name__": "__main__"}
for cell in cells:
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(cell, "<cell %d>" % len(printed), "exec"), namespace)
    except BaseException:
        printed.append({"out": out.getvalue(), "error": traceback.format_exc()})
        break
    printed.append({"out": out.getvalue(), "error": None})
json.dump(printed, open(sys.argv[2], "w"))
'''


def cells(text: str) -> list[tuple[str, str | None]]:
    """(code, expected output or None) of each python cell; a ```text box right after a cell is its output."""
    found = [(m["lang"], textwrap.dedent(m["body"])) for m in FENCE.finditer(text)]
    pairs = []
    for i, (lang, body) in enumerate(found):
        if lang == "python":
            after = found[i + 1] if i + 1 < len(found) else None
            pairs.append((body, after[1] if after and after[0] == "text" else None))
    return pairs


def run_notebook(text: str, folder: Path) -> list[str]:
    """Run the cells of a page in `folder`; AssertionError names the first cell that raised or printed otherwise."""
    pairs = cells(text)
    (folder / "cells.json").write_text(json.dumps([code for code, _ in pairs]))
    done = subprocess.run([sys.executable, "-c", DRIVER, "cells.json", "printed.json"], cwd=folder,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    printed = json.loads((folder / "printed.json").read_text())
    for n, ((code, expected), got) in enumerate(zip(pairs, printed)):
        assert got["error"] is None, f"cell {n} raised:\n{code}\n{got['error']}"
        if expected is not None:
            assert got["out"].rstrip("\n") == expected.rstrip("\n"), \
                f"cell {n} printed\n{got['out']}\ninstead of\n{expected}"
    assert len(printed) == len(pairs)
    return [got["out"] for got in printed]


@pytest.fixture(scope="module")
def project(tmp_path_factory, controller_fmu, plant_fmu):
    return make_project(tmp_path_factory.mktemp("notebook"), controller_fmu.path, plant_fmu.path)


@pytest.mark.slow
def test_the_python_page_runs_and_prints_what_it_shows(project):
    pairs = cells(PAGE.read_text())
    assert len(pairs) >= 6 and sum(expected is not None for _, expected in pairs) >= 6
    run_notebook(PAGE.read_text(), project)
    assert (project / "arm.png").stat().st_size > 1000 and b"<svg" in (project / "loop.svg").read_bytes()[:500]


@pytest.mark.parametrize("page,message", [
    ("```python\nprint(1 + 1)\n```\n\n```text\n3\n```\n", "cell 0 printed"),
    ("```python\nx = 1\n```\n\n```python\nprint(y)\n```\n", "cell 1 raised"),
    ("```python\nx = 2\n```\n\n```python\nprint(x)\n```\n\n```text\n2\n```\n", None),  # one namespace
])
def test_a_cell_that_raises_or_prints_otherwise_fails(tmp_path, page, message):
    if message is None:
        assert run_notebook(page, tmp_path) == ["", "2\n"]
        return
    with pytest.raises(AssertionError, match=message):
        run_notebook(page, tmp_path)
