"""--resume continues only the sweep that wrote the folder: any change to what a run depends on (the sweep file,
the SSP and every member inside it such as an .ssv start value, the signals file beside it, the FMUs) is refused
in one line naming what changed, and every part file is checked (it opens, its columns and dtypes, run indices in
range and once each, the parameter values of its runs, the identity it was written under). The contrast cases:
an untouched folder resumes, and what it gives equals a fresh sweep and the closed form y = u."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.experiments.loader import load_scenario
from cosim.formats.ssp import write_ssp
from cosim.master.system import Component, System
from cosim.sweep.engine import run_sweep
from cosim.sweep.store import SweepOutputError, read_results

ROOT = Path(__file__).resolve().parents[2]
TARGETS = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]


@pytest.fixture
def tiny(tmp_path, status_fmu):
    """A folder with an SSP of the C StatusFmu (y = u), a signals file beside it, and a sweep file over the step
    target, one run per part file."""
    system = System(components=(Component("s", status_fmu.path, {"fail_at": 1000000, "status_at_fail": 3}),))
    write_ssp(system, tmp_path / "tiny.ssp", name="tiny", stop_time=0.005)
    (tmp_path / "tiny.signals.yaml").write_text("record: [s.y]\n")
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({
        "name": "tiny", "kind": "sweep", "system": "tiny.ssp", "step": {"input": "s.u"}, "batch_size": 1,
        "observe": {"response": "s.y"}, "simulation": {"stop_time": 0.005, "step": 0.001},
        "parameters": {"grid": {"step.target": TARGETS}}, "metrics": ["final_error"],
        "expressions": {"y_final": "final(s.y)"}}))
    return path


def sweep(path: Path, out: Path, resume: bool = False) -> dict:
    return run_sweep(load_scenario(path), out, serial=True, resume=resume, progress=False)


def cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT), "PHD_COSIM_SWEEP_FLUSH_SECONDS": "0"},
                          timeout=300)


def finished(path: Path, out: Path) -> list[Path]:
    os.environ["PHD_COSIM_SWEEP_FLUSH_SECONDS"] = "0"  # a part file per run
    try:
        sweep(path, out)
    finally:
        del os.environ["PHD_COSIM_SWEEP_FLUSH_SECONDS"]
    parts = sorted((out / "parts").glob("part-*.npz"))
    assert len(parts) == len(TARGETS)
    return parts


def rewrite(part: Path, **changes) -> None:
    with np.load(part) as data:
        columns = {name: data[name] for name in data.files}
    for name, value in changes.items():
        if value is None:
            columns.pop(name)
        else:
            columns[name] = value
    with open(part, "wb") as f:
        np.savez(f, **columns)


def test_an_untouched_folder_resumes_and_gives_the_fresh_table(tiny, tmp_path):
    parts = finished(tiny, tmp_path / "out")
    parts[2].unlink()  # as if the sweep had been interrupted before this run
    summary = sweep(tiny, tmp_path / "out", resume=True)
    assert (summary["ran"], summary["skipped"]) == (1, len(TARGETS) - 1)
    table = read_results(tmp_path / "out")
    assert table["y_final"].tolist() == TARGETS and set(table["status"]) == {"ok"}  # y = u, exactly


def test_an_edited_signals_file_beside_the_ssp_is_refused_on_resume(tiny, tmp_path):
    out = tmp_path / "out"
    finished(tiny, out)
    (tmp_path / "tiny.signals.yaml").write_text("record: [s.y]\nsignals:\n  s.u: {kind: constant, value: 7.0}\n")
    with pytest.raises(SweepOutputError, match=r"the file tiny\.signals\.yaml"):
        sweep(tiny, out, resume=True)
    fresh = sweep(tiny, tmp_path / "fresh")  # the contrast: the edit does change every row
    assert fresh["failed"] == 0 and read_results(tmp_path / "fresh")["y_final"].tolist() != TARGETS


def test_a_removed_signals_file_is_a_change_too(tiny, tmp_path):
    finished(tiny, tmp_path / "out")
    (tmp_path / "tiny.signals.yaml").unlink()
    with pytest.raises(SweepOutputError, match=r"tiny\.signals\.yaml \(now absent\)"):
        sweep(tiny, tmp_path / "out", resume=True)


def test_a_start_value_edited_inside_the_ssv_is_refused_on_resume(tiny, tmp_path):
    out = tmp_path / "out"
    finished(tiny, out)
    ssp = tmp_path / "tiny.ssp"
    with zipfile.ZipFile(ssp) as archive:
        members = {info.filename: archive.read(info) for info in archive.infolist()}
    ssv = next(name for name in members if name.endswith(".ssv"))
    assert b"1000000" in members[ssv]
    members[ssv] = members[ssv].replace(b"1000000", b"2", 1)  # StatusFmu now fails at step 2
    with zipfile.ZipFile(ssp, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.raises(SweepOutputError, match=r"\(the system, the file tiny\.ssp changed since"):
        sweep(tiny, out, resume=True)
    assert sweep(tiny, tmp_path / "fresh")["failed"] == len(TARGETS)  # the contrast: the value matters


def test_an_edited_sweep_file_is_refused_on_resume_in_one_line(tiny, tmp_path):
    finished(tiny, tmp_path / "out")
    spec = yaml.safe_load(tiny.read_text())
    spec["simulation"]["stop_time"] = 0.004
    tiny.write_text(yaml.safe_dump(spec))
    run = cli("sweep", tiny, "--out", tmp_path / "out", "--resume", "--serial", "--quiet", cwd=tmp_path)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert "another sweep" in run.stderr and "the spec" in run.stderr and "the settings" in run.stderr


def _damages(parts: list[Path], tiny: Path):
    """(what is done to the folder, what the refusal says): hand edits and damage of every kind."""
    index = lambda value: lambda: rewrite(parts[1], index=np.array([value], dtype=np.int64))  # noqa: E731
    return {
        "index -1": (index(-1), "run index -1 is outside 0..5"),
        "index past the end": (index(len(TARGETS)), "run index 6 is outside"),
        "a run twice": (index(0), "run 0 has a row already"),
        "index as float": (lambda: rewrite(parts[1], index=np.array([1.0])), "not whole numbers"),
        "a column missing": (lambda: rewrite(parts[1], y_final=None), "columns ['y_final'] are missing"),
        "an extra column": (lambda: rewrite(parts[1], extra=np.array([1.0])), "unknown columns ['extra']"),
        "status as a number": (lambda: rewrite(parts[1], status=np.array([1.0])), "column status is of dtype"),
        "two values in one row": (lambda: rewrite(parts[1], y_final=np.array([1.0, 2.0])), "column y_final has"),
        "an edited parameter": (lambda: rewrite(parts[1], **{"step.target": np.array([9.0])}),
                                "step.target = 9.0, but the sweep gives 1.0"),
        "no identity": (lambda: rewrite(parts[1], identity=None), "columns ['identity'] are missing"),
        "another identity": (lambda: rewrite(parts[1], identity=np.array("0" * 32)), "identity is not this"),
        "truncated": (lambda: parts[1].write_bytes(parts[1].read_bytes()[:40]), "cannot be read as an npz"),
        "not a zip": (lambda: parts[1].write_text("rows"), "cannot be read as an npz"),
    }


@pytest.mark.parametrize("damage", ["index -1", "index past the end", "a run twice", "index as float",
                                    "a column missing", "an extra column", "status as a number",
                                    "two values in one row", "an edited parameter", "no identity",
                                    "another identity", "truncated", "not a zip"])
def test_a_damaged_or_hand_edited_part_is_refused_naming_the_file(tiny, tmp_path, damage):
    out = tmp_path / "out"
    parts = finished(tiny, out)
    parts[-1].unlink()
    do, said = _damages(parts, tiny)[damage]
    do()
    with pytest.raises(SweepOutputError) as refused:
        sweep(tiny, out, resume=True)
    assert str(refused.value).startswith(f"{parts[1]}: ") and said in str(refused.value), str(refused.value)
    run = cli("sweep", tiny, "--out", out, "--resume", "--serial", "--quiet", cwd=tmp_path)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert str(parts[1]) in run.stderr and "Traceback" not in run.stderr
    parts[1].unlink()  # the remedy the message gives: its runs are run again
    assert sweep(tiny, out, resume=True)["ran"] == 2
    assert read_results(out)["y_final"].tolist() == TARGETS


def test_a_damaged_sweep_json_is_refused_in_one_line_on_resume(tiny, tmp_path):
    finished(tiny, tmp_path / "out")
    (tmp_path / "out" / "sweep.json").write_text('{"spec_hash": ')
    run = cli("sweep", tiny, "--out", tmp_path / "out", "--resume", "--serial", "--quiet", cwd=tmp_path)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert "sweep.json: --resume: cannot be read" in run.stderr
    fresh = cli("sweep", tiny, "--out", tmp_path / "out", "--serial", "--quiet", cwd=tmp_path)  # no --resume
    assert fresh.returncode == 0, fresh.stderr
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["runs"] == len(TARGETS)


def test_a_csv_table_named_by_the_signals_file_is_covered_by_the_system_digest(tiny, tmp_path):
    """No file digest names the CSV: the system the runs use is hashed as built, so its edit is still seen."""
    (tmp_path / "u.csv").write_text("time,u\n0.0,4.0\n")
    (tmp_path / "tiny.signals.yaml").write_text("signals:\n  s.u: {kind: table, csv: u.csv}\n")
    out = tmp_path / "out"
    finished(tiny, out)
    assert set(read_results(out)["y_final"].tolist()) == {4.0}  # the table drives s.u: y = u = 4
    (tmp_path / "u.csv").write_text("time,u\n0.0,5.0\n")
    with pytest.raises(SweepOutputError, match=r"\(the system changed since"):
        sweep(tiny, out, resume=True)
    (tmp_path / "u.csv").write_text("time,u\n0.0,4.0\n")  # the contrast: back as it was, the folder resumes
    assert sweep(tiny, out, resume=True)["ran"] == 0
