"""Every bad option or --set value of the CLI is refused with exit 2 and one line naming it, before any run or file
is written; start values are checked against the FMU (type, 32-bit Integers, causality, declared min/max) and by
the FMU itself (a dry initialization), so a bad --set never reaches the run."""
import json
import math
import zipfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.support.bad_input import refused
from cosim.cli import main
from cosim.master.execution import SimulationConfig


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    path = tmp_path_factory.mktemp("options") / "loop.ssp"
    assert main(["export-ssp", "--out", str(path), "--stop-time", "0.02"]) == 0
    return path


SIMULATE_CASES = [  # (extra arguments, texts the message must contain)
    (["--set", "ctrl.law=2.5"], ["--set ctrl.law=2.5", "Integer", "whole number"]),
    (["--set", "ctrl.law=4294967298"], ["ctrl.law = 4294967298", "32-bit"]),
    (["--set", "plant.seed=1.5"], ["plant.seed = 1.5", "whole number"]),
    (["--set", "ctrl.tau=3"], ["--set ctrl.tau=3", "is an output"]),
    (["--set", "plant.q=3"], ["plant.q is an output"]),
    (["--set", "plant.tau_cmd=1"], ["plant.tau_cmd is an input connected to ctrl.tau"]),
    (["--set", "ctrl.K=30"], ["no variable 'K'", "did you mean 'k'"]),
    (["--set", "ctrl.k=-1"], ["ctrl.k = -1", "declared range >= 0"]),
    (["--set", "plant.J=0"], ["plant: parameter J = 0.0 is not allowed; the inertia must be > 0"]),
    (["--set", "ctrl.beta=1.5"], ["ctrl.beta = 1.5 is outside its declared range 0 .. 1"]),
    (["--set", "ctrl.beta=1"], ["ctrl: parameter beta = 1.0 is outside the allowed range 0 <= beta < 1"]),
    (["--set", "ctrl.law=4"], ["ctrl.law = 4 is outside its declared range 1 .. 3"]),
    (["--set", "ctrl.k=nan"], ["ctrl.k = nan", "finite number"]),
    (["--set", "ctrl.k=abc"], ["ctrl.k = 'abc' is not allowed; it is a Real and needs a finite number"]),
    (["--set", "ctrl.k=1_0"], ["ctrl.k = '1_0' is not allowed"]),
    (["--set", "ctrl.k=٣"], ["ctrl.k = '٣' is not allowed"]),  # an Arabic-Indic 3: Python's float() takes it
    (["--step", "1_0"], ["argument --step: '1_0' is not a number"]),
    (["--set", "ctrl.law=true"], ["ctrl.law = 'true'", "it is an Integer and needs a whole number"]),
    (["--set", "ctl.k=1"], ["no component named 'ctl'", "did you mean 'ctrl'"]),
    (["--set", "plant.J"], ["expected component.variable=number"]),
    (["--stop-time", "-1"], ["stop_time = -1.0 s", "after start_time"]),
    (["--stop-time", "0"], ["stop_time = 0.0 s", "after start_time"]),
    (["--stop-time", "inf"], ["argument --stop-time: 'inf'", "finite"]),
    (["--stop-time", "nan"], ["argument --stop-time: 'nan'", "finite"]),
    (["--stop-time", "abc"], ["argument --stop-time: 'abc' is not a number"]),
    (["--stop-time", "0.0205"], ["does not divide"]),
    (["--discard-retries", "-1"], ["argument --discard-retries: '-1'", "from 0 to 20"]),
    (["--discard-retries", "2.5"], ["argument --discard-retries: '2.5'", "whole number"]),
    (["--out", "results.mat"], ["--out", "results.mat", "'.mat' is not a known result format", ".csv or .npz"]),
    (["--out", "results"], ["no extension"]),
]


@pytest.mark.parametrize("extra,named", SIMULATE_CASES, ids=lambda x: " ".join(x) if isinstance(x, list) else "")
def test_bad_simulate_option_is_one_line_exit_2_and_writes_nothing(loop, tmp_path, capsys, monkeypatch, extra,
                                                                    named):
    monkeypatch.chdir(tmp_path)
    out = [] if "--out" in extra else ["--out", str(tmp_path / "r.csv")]
    refused(capsys, ["simulate", loop, "--step", "1e-3", "--quiet", *out, *extra], *named)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("step,named", [("-1e-3", "argument --step: '-1e-3' is not allowed; it must be > 0"),
                                        ("--step=-1e-3", "argument --step: '-1e-3'"),
                                        ("0", "argument --step: '0'"), ("inf", "argument --step: 'inf'"),
                                        ("-.5", "argument --step: '-.5'"), ("1e-320", "too small")])
def test_bad_step_is_refused_by_name(loop, tmp_path, capsys, step, named):
    args = [step] if step.startswith("--") else ["--step", step]
    refused(capsys, ["simulate", loop, *args, "--out", tmp_path / "r.csv"], named)
    assert not (tmp_path / "r.csv").exists()


def test_output_path_is_checked_before_the_run(loop, tmp_path, capsys):
    refused(capsys, ["simulate", loop, "--step", "1e-3", "--out", tmp_path], "is a folder")
    refused(capsys, ["simulate", loop, "--step", "1e-3", "--out", tmp_path / "no" / "r.csv"], "does not exist")
    long_name = "r" * 221 + ".csv"  # 225 bytes: fits NAME_MAX (255) alone, not with its '.NAME.phd-cosim.PID.X.part' twin
    refused(capsys, ["simulate", loop, "--step", "1e-3", "--out", tmp_path / long_name], "temporary twin")
    (tmp_path / "a_file").write_text("")
    refused(capsys, ["simulate", loop, "--step", "1e-3", "--out", tmp_path / "a_file" / "r.csv"], "is not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_simulate_an_fmu_named_ssp_says_that_it_is_an_fmu(loop, tmp_path, capsys):
    fmu = tmp_path / "PHDController.ssp"  # an .fmu runs alone (tests/hosts/test_simulate_a_single_fmu_like_fmpy.py)
    with zipfile.ZipFile(loop) as archive:
        fmu.write_bytes(archive.read("resources/PHDController.fmu"))
    refused(capsys, ["simulate", fmu, "--step", "1e-3", "--out", tmp_path / "r.csv"], "is an FMU, not an SSP")


@pytest.mark.parametrize("args,named", [
    (["--set", "ctrl.beta=2"], ["ctrl.beta = 2"]), (["--set", "ctrl.beta=1"], ["beta = 1.0"]),
    (["--set", "ctrl.law=2.5"], ["ctrl.law = 2.5"]), (["--set", "ctrl.tau=3"], ["is an output"]),
    (["--stop-time", "-1"], ["argument --stop-time: '-1'"]), (["--stop-time", "nan"], ["'nan'"]),
    (["--stop-time", "inf"], ["'inf'"]), (["--stop-time", "0"], ["'0'", "> 0"]),
])
def test_export_ssp_refuses_what_cannot_run_and_writes_nothing(tmp_path, capsys, args, named):
    refused(capsys, ["export-ssp", "--out", tmp_path / "x.ssp", *args], *named)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("workers", ["0", "-3", "1.5", "x"])
def test_paper_workers_must_be_a_positive_whole_number(tmp_path, capsys, workers):
    refused(capsys, ["paper", "--out", tmp_path / "p", "--workers", workers], "argument --workers", repr(workers))
    assert not (tmp_path / "p").exists()


def test_match_json_never_prints_infinity(capsys):
    refused(capsys, ["match", "--k-pd", "1e308", "--b-pd", "1e-308", "--inertia", "1e308", "--json"], "k_phd = inf")
    assert main(["match", "--k-pd", "1000", "--b-pd", "89.44", "--inertia", "50", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert all(math.isfinite(v) for v in data.values())
    refused(capsys, ["match", "--k-pd", "-1e3", "--b-pd", "1", "--inertia", "1"], "argument --k-pd: '-1e3'")


def test_run_names_what_it_was_given(loop, tmp_path, capsys):
    refused(capsys, ["run", loop, "--out", tmp_path / "o"], "loop.ssp", "is not a text (YAML)", "phd-cosim simulate")
    refused(capsys, ["run", "nosuch", "--out", tmp_path / "o"], "nosuch: no such file", "t1_t3_steps",
            "hysteresis_loops")
    assert not (tmp_path / "o").exists()


def test_run_points_a_check_scenario_to_check(tmp_path, capsys):
    """kind: system belongs to the checks layer: `run` says where it runs (it was KeyError: 'system', exit 1)."""
    from pathlib import Path

    scenario = Path(__file__).resolve().parents[2] / "examples" / "ci" / "my_plant_in_ssp.yaml"
    refused(capsys, ["run", scenario, "--out", tmp_path / "o"], "kind: system is run by `phd-cosim check",
            "`run` runs the kinds step, stability")
    assert not (tmp_path / "o").exists()


def test_usage_errors_are_one_line(capsys):
    refused(capsys, ["simulate"], "required")
    refused(capsys, ["simulate", "x.ssp", "--algorithm", "rk4"], "argument --algorithm", "'rk4'")


@pytest.mark.parametrize("stop,step,steps", [(1e9, 0.3, None), (2.0, 1e-3, 2000), (30.0, 1e-5, 3_000_000),
                                             (0.3, 0.1, 3), (1.0, 0.3, None), (1.0 + 2e-9, 1e-3, None),
                                             (1e6, 1e-5, "beyond the bound")])
def test_step_divides_the_run_within_an_absolute_tolerance(stop, step, steps):
    """30 s / 1e-5 s is 2999999.9999999995 in floats: whole within the division's resolution. 1e6 s / 1e-5 s
    divides too, but is 10^11 steps, beyond cosim.master.time_grid.MAX_STEPS."""
    config = SimulationConfig(stop_time=stop, step=step)
    if steps is None:
        with pytest.raises(ValueError, match="does not divide"):
            config.steps()
    elif isinstance(steps, str):
        with pytest.raises(ValueError, match="macro steps; at most 10000000"):
            config.steps()
    else:
        assert config.steps() == steps


def test_a_valid_set_still_runs(loop, tmp_path, capsys):
    assert main(["simulate", str(loop), "--step", "1e-3", "--quiet", "--set", "ctrl.law=2", "--set", "ctrl.b=1.0",
                 "--set", "plant.J=0.5", "--out", str(tmp_path / "r.csv")]) == 0
    assert (tmp_path / "r.csv").is_file()


def test_output_folders_are_checked_before_any_work(tmp_path, capsys):
    (tmp_path / "a_file").write_text("")
    for command in ("build", "paper", "run"):
        scenario = ["t1_t3_steps"] if command == "run" else []
        refused(capsys, [command, *scenario, "--out", tmp_path / "a_file"], "--out", "a_file", "not a folder")
        refused(capsys, [command, *scenario, "--out", tmp_path / "a_file" / "sub"], "is not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(target=st.sampled_from(["ctrl.law", "ctrl.k", "ctrl.beta", "ctrl.tau", "plant.J", "plant.seed", "plant.q0",
                               "plant.tau_cmd", "ctrl.K", "x.y", "ctrl", ""]),
       text=st.one_of(st.text(max_size=6), st.sampled_from(["2.5", "1e400", "-0", "nan", "4294967298", "true", "3",
                                                            "0.5", "-1", "1_0", " 2 "])))
def test_any_set_item_runs_or_is_refused_in_one_line(loop, tmp_path, capsys, target, text):
    code = main(["simulate", str(loop), "--step", "1e-3", "--quiet", "--set", f"{target}={text}", "--out",
                 str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code in (0, 2), err
    assert err.count("\n") == (0 if code == 0 else 1) and "Traceback" not in err, err
