"""`phd-cosim info`, `plot`, `--version`, and the recording options of `simulate`, through the CLI."""
import json
import shutil
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from tests.support.cli_run import build_plain_integrator, cli
from cosim.formats.results import read_csv

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def plain_fmu(tmp_path_factory):
    return build_plain_integrator(tmp_path_factory.mktemp("plain"))


def typed(text, kind):
    if text is None:
        return None
    return {"Real": float, "Integer": int, "Enumeration": int}.get(kind, lambda x: x == "true")(text) \
        if kind != "String" else text


@pytest.mark.parametrize("which", ["controller", "plant", "plain"])
def test_info_json_equals_fmpys_model_description(which, controller_fmu, plant_fmu, plain_fmu):
    path = {"controller": controller_fmu.path, "plant": plant_fmu.path, "plain": plain_fmu}[which]
    run = cli("info", path, "--json")
    assert run.returncode == 0, run.stderr
    info = json.loads(run.stdout)
    md = read_model_description(str(path))
    assert (info["fmiVersion"], info["guid"], info["modelName"]) == (md.fmiVersion, md.guid, md.modelName)
    assert info["modelIdentifier"] == md.coSimulation.modelIdentifier
    for name in ("canGetAndSetFMUstate", "canSerializeFMUstate", "canHandleVariableCommunicationStepSize",
                 "needsExecutionTool"):
        assert info["capabilities"][name] == bool(getattr(md.coSimulation, name)), name
    experiment = md.defaultExperiment
    assert info["defaultExperiment"] == (None if experiment is None else {
        k: None if getattr(experiment, k) is None else float(getattr(experiment, k))
        for k in ("startTime", "stopTime", "stepSize", "tolerance")})
    with zipfile.ZipFile(path) as archive:
        assert info["platforms"] == sorted({n.split("/")[1] for n in archive.namelist()
                                            if n.startswith("binaries/") and n.count("/") > 1})
    assert [v["name"] for v in info["variables"]] == [v.name for v in md.modelVariables]
    for ours, theirs in zip(info["variables"], md.modelVariables):
        declared = theirs.declaredType
        for key in ("valueReference", "causality", "variability", "initial", "type", "description"):
            assert ours[key] == getattr(theirs, key), (theirs.name, key)
        assert ours["unit"] == (theirs.unit or (declared.unit if declared else None)), theirs.name
        assert ours["start"] == typed(theirs.start, theirs.type), theirs.name
        for key in ("min", "max"):
            value = getattr(theirs, key) if getattr(theirs, key) is not None else \
                (getattr(declared, key, None) if declared else None)
            assert ours[key] == typed(value, theirs.type), (theirs.name, key)


def test_info_shows_the_contract_of_the_controller(controller_fmu):
    """Values read off the FMI contract, so that a comparison of two empty lists cannot pass above."""
    info = json.loads(cli("info", controller_fmu.path, "--json").stdout)
    by_name = {v["name"]: v for v in info["variables"]}
    assert by_name["tau"]["causality"] == "output" and by_name["tau"]["unit"] == "N.m"
    assert (by_name["law"]["type"], by_name["law"]["min"], by_name["law"]["max"]) == ("Integer", 1, 3)
    assert by_name["k"]["start"] == 52.79 and info["capabilities"]["canGetAndSetFMUstate"] is True
    text = cli("info", controller_fmu.path).stdout
    assert "N.m/rad" in text and info["guid"] in text and "linux64" in text


def test_info_of_an_ssp_lists_components_connections_and_parameter_sets(tmp_path):
    ssp = tmp_path / "loop.ssp"
    assert cli("export-ssp", "--out", ssp, "--set", "plant.J=0.5").returncode == 0
    info = json.loads(cli("info", ssp, "--json").stdout)
    assert [c["name"] for c in info["components"]] == ["ctrl", "plant"]
    assert {"from": "ctrl.tau", "to": "plant.tau_cmd", "gain": 1.0, "offset": 0.0} in info["connections"]
    assert info["parameterSets"]["plant"]["J"] == 0.5 and info["parameterSets"]["ctrl"]["q_des"] == 1.0
    assert "plant.q_meas -> ctrl.q" in cli("info", ssp).stdout


def test_info_of_a_bad_file_exits_2(tmp_path):
    bad = tmp_path / "x.fmu"
    bad.write_text("not a zip")
    for path in (bad, tmp_path / "missing.ssp", tmp_path / "x.txt"):
        run = cli("info", path)
        assert run.returncode == 2 and str(path.name) in run.stderr and run.stderr.count("\n") == 1, run.stderr


def test_version_prints_the_package_and_the_standards():
    run = cli("--version")
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert run.returncode == 0 and run.stdout.strip() == (
        f"phd-cosim {version} (FMI 2.0 co-simulation and model exchange, FMI 3.0 co-simulation with Event Mode, "
        "periodic and triggered input clocks, output clocks and early return, FMI 3.0 model exchange; SSP 1.0)")


@pytest.fixture(scope="module")
def plant_run(tmp_path_factory, plant_fmu):
    """The plant alone under a held 1 N.m command, recorded as CSV beside a copy of its FMU."""
    folder = tmp_path_factory.mktemp("plot")
    shutil.copy(plant_fmu.path, folder / "ArmPlant.fmu")
    run = cli("simulate", folder / "ArmPlant.fmu", "--set", "tau_cmd=1", "--set", "mgl=0", "--stop-time", "0.5",
              "--record", "q", "qd", "--out", folder / "r.csv", "--quiet")
    assert run.returncode == 0, run.stderr
    return folder


def line_pixels(png: Path) -> int:
    """Pixels of matplotlib's first line colour (C0, #1f77b4), to tell a drawn curve from a blank canvas."""
    import matplotlib.image

    image = matplotlib.image.imread(str(png))[..., :3]
    return int(np.sum(np.all(np.abs(image - np.array([0x1f, 0x77, 0xb4]) / 255) < 0.08, axis=-1)))


def test_plot_writes_a_png_with_one_axis_per_unit(plant_run):
    import matplotlib.image

    run = cli("plot", plant_run / "r.csv", "--out", plant_run / "fig.png")
    assert run.returncode == 0, run.stderr
    image = matplotlib.image.imread(str(plant_run / "fig.png"))
    assert image.shape[:2] == (520, 800)  # 8 in wide, 2.2 in per axis + 0.8, 100 dpi: two units (rad, rad/s)
    non_white = np.sum(np.any(image[..., :3] < 0.95, axis=-1))
    assert 5000 < non_white < 0.5 * image.shape[0] * image.shape[1]
    assert line_pixels(plant_run / "fig.png") > 500
    alone = plant_run / "alone"
    alone.mkdir(exist_ok=True)
    shutil.copy(plant_run / "r.csv", alone / "r.csv")  # no FMU beside it: no units, one axis
    assert cli("plot", alone / "r.csv", "ArmPlant.q", "--out", alone / "q.png", cwd=alone).returncode == 0
    assert matplotlib.image.imread(str(alone / "q.png")).shape[:2] == (300, 800)


def test_plot_writes_svg_and_pdf_by_suffix_and_refuses_others(plant_run):
    assert cli("plot", plant_run / "r.csv", "--out", plant_run / "fig.svg").returncode == 0
    assert b"<svg" in (plant_run / "fig.svg").read_bytes()[:500]
    assert cli("plot", plant_run / "r.csv", "--out", plant_run / "fig.pdf").returncode == 0
    assert (plant_run / "fig.pdf").read_bytes().startswith(b"%PDF")
    for args, message in ((["--out", plant_run / "fig.jpg"], "'.jpg' is not a known figure format; use .png or .svg or .pdf"),
                          (["ArmPlant.tau"], "variable 'ArmPlant.tau' is not in the result")):
        run = cli("plot", plant_run / "r.csv", *args)
        assert run.returncode == 2 and message in run.stderr and run.stderr.count("\n") == 1, run.stderr


def test_simulate_plot_uses_the_units_in_the_npz(plant_fmu, tmp_path):
    run = cli("simulate", plant_fmu.path, "--set", "tau_cmd=1", "--stop-time", "0.2", "--record", "q", "qd",
              "tau_act", "--out", tmp_path / "r.npz", "--plot", "--show", "--quiet")
    assert run.returncode == 0, run.stderr
    import matplotlib.image

    assert matplotlib.image.imread(str(tmp_path / "r.png")).shape[:2] == (740, 800)  # rad, rad/s, N.m


def test_record_patterns_and_output_interval_on_an_exact_grid(tmp_path, controller_fmu, plant_fmu):
    system = tmp_path / "system.yaml"
    system.write_text(f"""components:
  ctrl: {{fmu: {controller_fmu.path}, start: {{law: 2, k: 30.0, b: 1.83, q_des: 1.0}}}}
  plant: {{fmu: {plant_fmu.path}}}
connections:
  - {{from: plant.q_meas, to: ctrl.q}}
  - {{from: plant.qd_meas, to: ctrl.qd}}
  - {{from: ctrl.tau, to: plant.tau_cmd}}
""")
    out = tmp_path / "r.csv"
    run = cli("simulate", system, "--start-time", "0.1", "--stop-time", "0.5", "--step", "0.001",
              "--output-interval", "0.01", "--record", "plant.q*", "*.tau", "--out", out, "--quiet")
    assert run.returncode == 0, run.stderr
    md = read_model_description(str(plant_fmu.path))
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["time"] + [f"plant.{v.name}" for v in md.modelVariables if v.name.startswith("q")] + \
        ["ctrl.tau"]
    texts = [line.split(",")[0] for line in out.read_text().splitlines()[1:]]
    assert texts == [repr(n / 100) for n in range(10, 51)]  # 0.1, 0.11, ... 0.5: n/100 is the nearest float
    assert texts == [repr(round(t, 12)) for t in read_csv(out)["time"].tolist()]
    run = cli("simulate", system, "--stop-time", "0.5", "--step", "0.001", "--output-interval", "0.3",
              "--out", out)
    assert run.returncode == 2 and "does not divide the run of 500 steps" in run.stderr


def test_run_and_paper_show_a_progress_bar_unless_quiet(monkeypatch):
    import cosim.cli
    import cosim.experiments.paper

    seen = []
    monkeypatch.setattr(cosim.experiments.paper, "write_paper", lambda out, **options:
                        seen.append(options.get("progress", False)) or {"step": [], "runtime_s": 0.0})
    assert cosim.cli.main(["paper", "--out", "unused"]) == 0
    assert cosim.cli.main(["paper", "--out", "unused", "--quiet"]) == 0
    assert cosim.cli.main(["run", "t1_t3_steps", "--out", "unused", "--quiet"]) == 0
    assert seen == [True, False, False]


def test_the_progress_bar_counts_scenarios_on_a_terminal(monkeypatch, capsys):
    import io
    import sys

    import cosim.experiments.paper

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    monkeypatch.setattr(cosim.experiments.paper, "run_scenario", lambda path, fmus: {"path": path})
    paths = [Path(f"{name}.yaml") for name in "abc"]
    assert cosim.experiments.paper.run_all(paths, {}, workers=1, progress=True) == [{"path": p} for p in paths]
    assert "3/3" in terminal.getvalue() and "scenario" in terminal.getvalue()
    quiet = Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    cosim.experiments.paper.run_all(paths, {}, workers=1, progress=False)
    assert quiet.getvalue() == ""
