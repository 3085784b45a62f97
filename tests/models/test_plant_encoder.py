"""ArmPlant's encoder: seeded noise, exact quantization levels, backward-difference velocity, ideal when off."""
import numpy as np

from tests.support.plant_runs import run_plant

SWING = dict(mgl=2.0, q0=1.0, sea_wn=0.0, sea_delay=0.0)


def test_ideal_encoder_reports_the_state(plant_fmu):
    r = run_plant(plant_fmu, SWING, 300)
    assert np.array_equal(r["q_meas"], r["q"]) and np.array_equal(r["qd_meas"], r["qd"])


def test_same_seed_same_noise_other_seed_other_noise(plant_fmu):
    a = run_plant(plant_fmu, dict(SWING, noise_std=1e-3, seed=7), 300)
    b = run_plant(plant_fmu, dict(SWING, noise_std=1e-3, seed=7), 300)
    c = run_plant(plant_fmu, dict(SWING, noise_std=1e-3, seed=8), 300)
    assert np.array_equal(a["q_meas"], b["q_meas"])
    assert np.all(a["q_meas"] != c["q_meas"])
    noise = a["q_meas"] - a["q"]
    assert abs(np.mean(noise)) < 3e-4 and 0.8e-3 < np.std(noise) < 1.2e-3  # N(0, 1e-3^2), 301 samples


def test_quantization_levels_are_exact_multiples_of_the_resolution(plant_fmu):
    res = 2 * np.pi / 4096
    r = run_plant(plant_fmu, dict(SWING, enc_res=res), 500)
    counts = r["q_meas"] / res
    assert np.array_equal(r["q_meas"], np.round(counts) * res)  # k * enc_res, k an integer, to the last bit
    assert np.all(np.abs(r["q_meas"] - r["q"]) <= res / 2 + 1e-15)
    assert len(np.unique(counts)) > 50


def test_velocity_is_the_backward_difference_of_the_measured_angle(plant_fmu):
    h = 1e-3
    r = run_plant(plant_fmu, dict(SWING, enc_res=1e-4, noise_std=1e-5, seed=3), 200, h=h)
    assert r["qd_meas"][0] == 0.0  # qd0: no earlier sample at initialization
    assert np.allclose(r["qd_meas"][1:], np.diff(r["q_meas"]) / h, rtol=0, atol=1e-12)
