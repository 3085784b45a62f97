"""Eqs. (6) and (10)-(13) reproduce Table I, and the matched PHD and PD predictions agree (closed forms)."""
import json
import math
import subprocess
import sys

import pytest

from cosim.analysis.matching import (beta_matching_overshoot, k_phd_matching_frequency, match_pd,
                                     pd_damped_frequency, pd_overshoot_pct, phd_damped_frequency,
                                     phd_damped_frequency_from_stiffnesses, phd_overshoot_pct, phd_peak_ratio,
                                     phd_stiffnesses)


@pytest.mark.parametrize("b_pd,beta,k_phd", [(89.44, 0.5658, 1288.0), (178.89, 0.879, 2727.0)])
def test_table_one_rows_t1_t2(b_pd, beta, k_phd):
    m = match_pd(1000.0, b_pd, 50.0)
    assert m.beta == pytest.approx(beta, abs=5e-4) and m.k_phd == pytest.approx(k_phd, abs=0.5), m


def test_t3_printed_beta_is_rounded():
    """Eq. (12) gives 0.9822 for zeta = 0.6, which the table prints as 0.98 (rounded)."""
    m = match_pd(1000.0, 268.33, 50.0)
    assert m.zeta == pytest.approx(0.6, abs=1e-5) and m.beta == pytest.approx(0.9822, abs=5e-5)
    assert round(m.beta, 2) == 0.98 and m.k_phd == pytest.approx(10770.0, rel=1e-3)


def test_f1_is_pd_k30_at_zeta_030():
    beta = beta_matching_overshoot(0.30)
    assert beta == pytest.approx(0.76, abs=5e-3)
    assert k_phd_matching_frequency(30.0, 0.30, beta) == pytest.approx(52.79, rel=2e-3)


def test_t4_matches_pd_30_183_near_0174():
    m = match_pd(30.0, 1.83, 0.174)
    assert m.beta == pytest.approx(0.88, abs=5e-3) and m.k_phd == pytest.approx(81.81, rel=5e-3)


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.4, 0.6, 0.8])
def test_matched_controllers_share_overshoot_and_frequency(zeta):
    k_pd, inertia = 1000.0, 50.0
    beta = beta_matching_overshoot(zeta)
    k_phd = k_phd_matching_frequency(k_pd, zeta, beta)
    assert phd_overshoot_pct(beta) == pytest.approx(pd_overshoot_pct(zeta), rel=1e-12)
    assert phd_damped_frequency(k_phd, beta, inertia) == pytest.approx(
        pd_damped_frequency(k_pd, zeta, inertia), rel=1e-12)


def test_phd_frequency_is_the_harmonic_mean_of_the_two_stiffnesses():
    """Eq. (8): 2 w1 w2 / (w1 + w2) with w1,2 = sqrt(k (1 -+ beta) / m) equals eq. (10)."""
    k, beta, m = 81.81, 0.88, 0.187
    w1, w2 = math.sqrt(k * (1 - beta) / m), math.sqrt(k * (1 + beta) / m)
    assert phd_damped_frequency(k, beta, m) == pytest.approx(2 * w1 * w2 / (w1 + w2), rel=1e-13)
    k1, k2 = phd_stiffnesses(k, beta)
    assert (k1, k2) == pytest.approx((k * 0.12, k * 1.88), rel=1e-15)
    assert phd_damped_frequency_from_stiffnesses(k1, k2, m) == pytest.approx(phd_damped_frequency(k, beta, m),
                                                                             rel=1e-13)


@pytest.mark.parametrize("beta", [0.1, 0.5658, 0.88, 0.9822])
def test_peak_ratio_of_the_two_stiffnesses_is_the_overshoot(beta):
    """Eq. (5) with eq. (4) gives eq. (6): 100 sqrt(k1 / k2) = 100 sqrt((1 - beta) / (1 + beta))."""
    assert 100 * phd_peak_ratio(*phd_stiffnesses(1000.0, beta)) == pytest.approx(phd_overshoot_pct(beta), rel=1e-14)


def test_overdamped_pd_has_no_match():
    with pytest.raises(ValueError, match="b_pd = 500.0 gives zeta"):
        match_pd(1000.0, 500.0, 50.0)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], capture_output=True, text=True)


def test_cli_match_prints_table_one_t1():
    text = run_cli("match", "--k-pd", "1000", "--b-pd", "89.44", "--inertia", "50")
    assert text.returncode == 0, text.stderr
    assert "beta  = 0.5658" in text.stdout and "k_PHD = 1288." in text.stdout, text.stdout
    as_json = run_cli("match", "--k-pd", "1000", "--b-pd", "89.44", "--inertia", "50", "--json")
    result = json.loads(as_json.stdout)
    assert round(result["beta"], 4) == 0.5658 and round(result["k_phd"]) == 1288
    assert result["overshoot_pct"] == pytest.approx(100 * math.sqrt((1 - result["beta"]) / (1 + result["beta"])))


def test_cli_match_rejects_bad_numbers_with_exit_code_2():
    text = run_cli("match", "--k-pd", "-5", "--b-pd", "1", "--inertia", "1")
    assert text.returncode == 2 and "argument --k-pd: '-5' is not allowed" in text.stderr, text.stderr
