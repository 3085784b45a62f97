"""A report path inside --out that names a file the tool owns there is refused before any run (exit 2, one
line): a figure this check writes (it is written after the reports and would replace them) or the folder's lock
file (removed when the check ends). A report of its own name in --out is written and survives the figures."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from lxml import etree

HYSTERESIS = {"name": "H", "kind": "hysteresis", "amplitude": 1.0, "omega": 6.283185307179586,
              "samples_per_period": 10_000_000,   # a run of minutes: a refusal in seconds came before it
              "settings": [{"name": "a", "k": 10.0, "beta": 0.5, "delta": 0.05, "nu": 0.05}],
              "expect": [{"where": {"setting": "a"}, "metric": "dissipated_energy_J", "near": "predicted",
                          "rtol": 0.05}]}
STEP = {"name": "My Step.1", "kind": "step", "nominal_inertia": 0.3, "inertias": [0.3], "target": 0.5,
        "simulation": {"step": 0.001, "stop_time": 0.3, "algorithm": "gauss-seidel"},
        "cases": [{"name": "m", "pd": {"k": 40.0, "b": 2.4}, "phd": {"match_pd": True, "delta": 0.01, "nu": 0.01}}],
        "expect": [{"metric": "overshoot_pct", "where": {"controller": "PHD"}, "max": 100.0}]}


def check(*args, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", "check", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def write(folder: Path, data: dict, name="s.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("data,owned,words", [
    (HYSTERESIS, "fig1_hysteresis_loops.png", "the figure"),
    (HYSTERESIS, "fig2_phases.png", "the figure"),
    (HYSTERESIS, ".phd-cosim.lock", "the lock file"),
    (STEP, "fig5_my_step_1_steps.png", "the figure"),
    ({**STEP, "inertias": [0.3, 0.6]}, "fig6_my_step_1_inertia_invariance.png", "the figure"),
])
@pytest.mark.parametrize("option", ["--junit", "--markdown", "--json"])
def test_a_report_on_a_file_the_tool_owns_in_out_is_refused_before_any_run(tmp_path, data, owned, words,
                                                                            option):
    path = write(tmp_path, {**data, "simulation": {**data["simulation"], "stop_time": 1e4}}
                 if data["kind"] == "step" else data)
    (tmp_path / "figs").mkdir()
    os.symlink(tmp_path / "figs", tmp_path / "link")   # the same folder under another name is the same file
    for report in (tmp_path / "figs" / owned, tmp_path / "link" / owned):
        start = time.monotonic()
        run = check(path, "--out", tmp_path / "figs", option, report, "--fmu-dir", tmp_path / "no fmus")
        assert run.returncode == 2, run.stderr
        assert run.stderr.startswith(f"phd-cosim check: {option} ") and words in run.stderr, run.stderr
        assert run.stderr.count("\n") == 1 and time.monotonic() - start < 60
    assert not (tmp_path / "figs" / owned).exists()


def test_a_report_of_its_own_name_in_out_is_written_beside_the_figure(tmp_path, controller_fmu, plant_fmu):
    fmus = Path(controller_fmu.path).parent
    path = write(tmp_path, STEP)
    out = tmp_path / "figs"
    run = check(path, "--out", out, "--junit", out / "steps.xml", "--fmu-dir", fmus, timeout=300)
    assert run.returncode == 0, run.stderr
    assert etree.fromstring((out / "steps.xml").read_bytes()).get("tests") == "1"
    assert (out / "fig5_my_step_1_steps.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
