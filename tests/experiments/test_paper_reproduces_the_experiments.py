"""CI scenario checks: the paper's claims are `expect:` entries of the bundled scenario files, and
`phd-cosim check cosim/experiments/data` holds the runs of the master and the FMUs to them (predictions from eqs.
(6), (11), (24) and eq. (3)'s loop area); `phd-cosim paper` keeps its outputs. A deliberately wrong expectation
shows that a failing check fails."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from lxml import etree

from cosim.experiments.loader import DATA

pytestmark = pytest.mark.slow

# every claim the paper's experiments make, by the scenario and expectation name that states it, and how many
# verdicts it gives (one per run, or per group)
CLAIMS = {
    ("T.1-T.3", "PHD overshoot is eq. (6)"): 9,
    ("T.1-T.3", "PHD overshoot is step-converged"): 9,
    ("T.1-T.3", "PHD overshoot is inertia invariant"): 3,
    ("T.1-T.3", "matched PHD and PD agree at the nominal inertia"): 3,
    ("T.1-T.3", "PD overshoot spreads with the inertia"): 1,
    ("T.1-T.3", "PD overshoot is eq. (11)"): 6,
    ("T.1-T.3", "PD overshoot grows with the inertia"): 3,
    ("T.4", "PHD overshoot spreads less than PD's"): 1,
    ("T.4", "both controllers settle on the hardware-like plant"): 4,
    ("T.4 stability", "PHD tolerates less delay than PD"): 1,
    ("T.4 stability", "PHD needs a faster torque loop than PD"): 1,
    ("F.1", "the ideal law with position input is eq. (24)"): 1,
    ("F.1", "torque input identification is coherent"): 1,
    ("Hysteresis loops", "the reference loop area is eq. (3)'s 2 k beta a^2 plus 4 nu a"): 1,
    ("Hysteresis loops", "larger nu dissipates more"): 1,
    ("Hysteresis loops", "larger delta dissipates less"): 1,
    ("Hysteresis loops", "larger beta dissipates more"): 1,
}


def check(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "check", *map(str, args)], capture_output=True,
                          text=True, timeout=900, cwd=cwd)


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    """One `check` of the bundled scenarios, with every report."""
    out = tmp_path_factory.mktemp("check")
    run = check(DATA, "--junit", out / "report.xml", "--markdown", out / "summary.md", "--json", out / "v.json")
    return run, out, json.loads((out / "v.json").read_text())


def test_check_of_the_bundled_scenarios_passes_and_prints_its_table(checked):
    run, _, report = checked
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr
    header = run.stdout.splitlines()[0].split()
    assert header == ["scenario", "run", "host", "expectation", "value", "bound", "result"]
    assert report["counts"] == {"PASS": sum(CLAIMS.values()), "FAIL": 0, "SKIP": 0}
    assert f"{sum(CLAIMS.values())} passed, 0 failed" in run.stdout


def test_every_claim_of_the_paper_is_an_expectation_of_the_bundled_files(checked):
    found = {}
    for v in checked[2]["verdicts"]:
        found[v["scenario"], v["name"]] = found.get((v["scenario"], v["name"]), 0) + 1
    assert found == CLAIMS


def test_phd_overshoot_halving_the_step_moves_it_less_than_0_05_points(checked):
    changes = [v for v in checked[2]["verdicts"] if v["rule"] == "converged"]
    assert len(changes) == 9 and all(0.0 <= v["value"] < 0.05 for v in changes), changes


def test_predictions_are_the_papers_closed_forms(checked):
    """The bounds the check used are eq. (6) for every PHD run (any inertia) and eq. (11) for PD."""
    from cosim.analysis import match_pd, pd_damping_ratio, pd_overshoot_pct

    cases = {"T.1": 89.44, "T.2": 178.89, "T.3": 268.33}
    for v in checked[2]["verdicts"]:
        if v["rule"] != "near" or v["scenario"] != "T.1-T.3":
            continue
        case, controller, inertia = v["run"].split("/")
        m = match_pd(1000.0, cases[case], 50.0)
        expected = m.overshoot_pct if controller == "PHD" else \
            pd_overshoot_pct(pd_damping_ratio(1000.0, cases[case], float(inertia)))
        assert float(v["bound"].split(" +- ")[0]) == pytest.approx(expected, rel=1e-5), v


def test_reports_for_ci_are_written(checked):
    _, out, _ = checked
    root = etree.parse(str(out / "report.xml")).getroot()
    assert root.tag == "testsuites" and root.get("tests") == str(sum(CLAIMS.values())) and root.get("failures") == "0"
    assert len(root.findall("testsuite")) == 5 and len(root.findall("testsuite/testcase")) == sum(CLAIMS.values())
    summary = (out / "summary.md").read_text()
    assert summary.startswith("## phd-cosim check") and "| T.4 stability | PHD |" in summary


def test_a_deliberately_wrong_expectation_fails_the_check(tmp_path):
    scenario = yaml.safe_load((DATA / "hysteresis_loops.yaml").read_text())
    scenario["expect"] = [{"name": "deliberately wrong: the reference loop dissipates nothing",
                           "where": {"setting": "(a) reference"}, "metric": "dissipated_energy_J", "max": 1.0}]
    path = tmp_path / "wrong.yaml"
    path.write_text(yaml.safe_dump(scenario))
    run = check(path, "--junit", tmp_path / "r.xml", "--workers", "1")
    assert run.returncode == 1, run.stdout + run.stderr
    assert "FAIL" in run.stdout and "0 passed, 1 failed" in run.stdout
    (failure,) = etree.parse(str(tmp_path / "r.xml")).getroot().findall("testsuite/testcase/failure")
    assert "dissipated_energy_J = 10.04" in failure.get("message") and "[-inf, 1]" in failure.get("message")


@pytest.mark.parametrize("text,code,message", [
    ("name: x\nkind: hysteresis\namplitude: 1.0\nomega: 1.0\nsamples_per_period: 100\n"
     "settings: [{name: a, k: 1.0, beta: 0.5, delta: 0.1, nu: 0.1}]\nexpect: [{metric: energy, max: 1}]\n", 2,
     "expect[0].metric: 'energy' is not a metric of a hysteresis scenario"),
    ("name: x\nkind: hysteresis\namplitude: 1.0\nomega: 1.0\nsamples_per_period: 100\n"
     "settings: [{name: a, k: 1.0, beta: 0.5, delta: 0.1, nu: 0.1}]\n", 2, "no expectations found"),
])
def test_bad_or_empty_files_exit_2_in_one_line(tmp_path, text, code, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    run = check(path, "--workers", "1")
    assert run.returncode == code and message in run.stderr and len(run.stderr.strip().splitlines()) == 1, \
        run.stderr
    assert run.stdout == ""


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "paper", "--out", str(out)], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    return out, json.loads((out / "results.json").read_text())


def test_results_json_keeps_its_contract(paper):
    out, results = paper
    row = results["step"][0]
    assert set(row) >= {"case", "controller", "inertia", "overshoot_pct", "peak_time_s", "predicted_overshoot_pct"}
    assert {r["case"] for r in results["step"]} == {"T.1", "T.2", "T.3", "T.4"}
    assert set(results["frequency"]) >= {"position_input", "position_input_ideal", "torque_input",
                                         "torque_input_hardware", "model"}
    assert set(results["frequency"]["torque_input"][0]) == {"omega", "re", "im", "coherence"}
    for name in ("fig1_hysteresis_loops.png", "fig2_phases.png", "fig5_t_1_t_3_steps.png",
                 "fig6_t_4_inertia_invariance.png", "fig7_f_1_impedance.png", "map_t_4_map_bandwidth_x_delay.png",
                 "map_t_4_map_inertia_x_delay.png", "report.md"):
        assert (out / name).stat().st_size > 1000, name
    assert "| T.1 | PHD | 15 | 52.66 |" in (out / "report.md").read_text()


def test_readme_quotes_the_overshoots_of_the_current_code(paper):
    """README's table of T.1-T.3 overshoots is the one this code produces (rounded to 2 decimals)."""
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    rows = {(r["case"], r["controller"]): r for r in paper[1]["step"] if r["case"] != "T.4"}
    for (case, controller) in rows:
        values = [r["overshoot_pct"] for r in paper[1]["step"] if (r["case"], r["controller"]) == (case, controller)]
        text = " / ".join("0" if abs(v) < 0.005 else f"{v:.2f}" for v in values)
        assert text in readme, (case, controller, text)


def test_design_maps_agree_with_the_bisection_and_the_step_runs(paper):
    """The maps' grid points on either side of the bisected margins (with the default 1 ms delay) settle or not
    as the bisection says, and their operating point is T.4's step run on the 0.187 kg.m2 arm (the maps run the
    native C twins when gcc is there, the step runs the pythonfmu FMUs)."""
    _, results = paper
    bandwidth = results["sweeps"]["T.4 map bandwidth x delay"]["controllers"]
    inertia = results["sweeps"]["T.4 map inertia x delay"]["controllers"]
    margins = results["stability"]
    for controller in ("PHD", "PD"):
        lowest = margins[controller]["lowest_bandwidth_hz"]["boundary"]
        at_1ms = next(b for b in bandwidth[controller]["boundary"] if b["plant.sea_delay"] == 0.001)
        found = at_1ms["lowest_stable_plant.sea_wn"] / (2 * math.pi)
        assert lowest <= found + 1e-9 and found - lowest < 5.0 + 1e-9, (controller, lowest, found)  # 5 Hz grid
        step = next(r for r in results["step"] if r["case"] == "T.4" and r["controller"] == controller
                    and r["inertia"] == 0.187)
        assert inertia[controller]["operating_point"]["overshoot_pct"] == pytest.approx(step["overshoot_pct"],
                                                                                        rel=1e-12)
        # 30 Hz there is 30 * 2 pi, which may differ from the plant's default in the last bit: the 17-bit encoder
        # then rounds a few readings the other way
        assert bandwidth[controller]["operating_point"]["overshoot_pct"] == pytest.approx(step["overshoot_pct"],
                                                                                          rel=1e-4)
    phd, pd = (sum(b["lowest_stable_plant.sea_wn"] is not None for b in bandwidth[c]["boundary"])
               for c in ("PHD", "PD"))
    assert phd < pd  # PHD loses stability at delays PD still tolerates (Sec. VI)


@pytest.mark.slow
@pytest.mark.gcc
def test_native_fmus_give_identical_numbers(paper, tmp_path):
    """`paper --fmus native` (the C twins, compiled loop) writes the same results.json, every number equal."""
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "paper", "--fmus", "native", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    native = json.loads((tmp_path / "results.json").read_text())
    python = dict(paper[1])
    assert native.pop("runtime_s") > 0 and python.pop("runtime_s") > 0
    assert native == python
    assert len(native["step"]) == 22
