"""CI scenario checks: `phd-cosim paper` runs every scenario through the master and the FMUs, and its results keep
the paper's claims true (thresholds from the issue; predictions from eqs. (6), (11), (19), (24))."""
import json
import math
import subprocess
import sys
from collections import defaultdict

import pytest

from cosim.analysis import phd_overshoot_pct


@pytest.fixture(scope="session")
def paper(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    run = subprocess.run([sys.executable, "-m", "cosim.cli", "paper", "--out", str(out)], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    return out, json.loads((out / "results.json").read_text())


def overshoots(results, case):
    by = defaultdict(dict)
    for row in results["step"]:
        if row["case"] == case:
            by[row["controller"]][row["inertia"]] = row["overshoot_pct"]
    return by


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


@pytest.mark.parametrize("case", ["T.1", "T.2", "T.3"])
def test_phd_overshoot_is_inertia_invariant_and_predicted_by_eq6(paper, case):
    _, results = paper
    phd = overshoots(results, case)["PHD"]
    beta = next(g["beta"] for g in results["gains"] if g["case"] == case)
    assert max(phd.values()) - min(phd.values()) <= 1.5, phd
    assert all(abs(v - phd_overshoot_pct(beta)) <= 2.0 for v in phd.values()), (phd, phd_overshoot_pct(beta))


@pytest.mark.parametrize("case", ["T.1", "T.2", "T.3"])
def test_matched_phd_and_pd_agree_at_the_nominal_inertia(paper, case):
    by = overshoots(paper[1], case)
    assert abs(by["PHD"][50.0] - by["PD"][50.0]) <= 1.0, by


def test_pd_overshoot_spreads_with_the_inertia(paper):
    pd = overshoots(paper[1], "T.1")["PD"]
    assert max(pd.values()) - min(pd.values()) >= 40.0, pd


def test_t4_phd_overshoot_ratio_is_closer_to_one_than_pd(paper):
    by = overshoots(paper[1], "T.4")
    ratio = {c: by[c][max(by[c])] / by[c][min(by[c])] for c in ("PHD", "PD")}
    assert abs(ratio["PHD"] - 1.0) < abs(ratio["PD"] - 1.0), ratio


def test_f1_ideal_law_with_position_input_is_eq24(paper):
    _, results = paper
    k, beta, m = 52.79, 0.76, 0.187
    for point in results["frequency"]["position_input_ideal"]:
        w = point["omega"]
        model = complex(-m * w * w + k, 2 * k * beta / math.pi)
        assert abs(complex(point["re"], point["im"]) - model) / abs(model) < 1e-3, point


def test_torque_input_identification_is_coherent(paper):
    coherence = [p["coherence"] for p in paper[1]["frequency"]["torque_input"]]
    assert sorted(coherence)[len(coherence) // 2] > 0.95


def test_loop_areas_follow_the_paper(paper):
    """Sec. IV-A: increasing nu, decreasing delta and increasing beta dissipate more energy."""
    energy = {h["name"][:3]: h["dissipated_energy_J"] for h in paper[1]["hysteresis"]}
    assert energy["(b)"] > energy["(a)"] and energy["(c)"] < energy["(a)"] and energy["(d)"] > energy["(a)"]
    # the reference is close to eq. (3)'s closed form 2 k beta a^2 plus the Coulomb part 4 nu a
    assert energy["(a)"] == pytest.approx(2 * 10.0 * 0.5 + 4 * 0.05, rel=0.05)


def test_phd_is_the_more_lag_sensitive_controller(paper):
    s = paper[1]["stability"]
    assert s["PHD"]["largest_delay_s"]["boundary"] < s["PD"]["largest_delay_s"]["boundary"]
    assert s["PHD"]["lowest_bandwidth_hz"]["boundary"] > s["PD"]["lowest_bandwidth_hz"]["boundary"]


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
