"""PHDController.fmu: tau after initialization and after each doStep is the law on the inputs held at the step start.

Expected values are written out here from the paper's equations, not taken from fmu_src/phd_law.py.
"""
import math

import numpy as np
import pytest
from scipy.signal import cont2discrete, dlsim

H = 1e-3
INPUTS = [(1.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.2, 3.0), (1.0, 0.0, 0.9, -0.5), (0.0, 0.4, -0.3, 0.0),
          (-0.5, -1.0, 0.1, 2.0), (0.2, 0.0, 0.2, 0.0)]


def eq20(dq, dqd, k, beta, delta, nu):
    return k * dq + (k * beta * abs(dq) + nu) * dqd / (abs(dqd) + delta)


def eq3(dq, dqd, k, beta):
    return k * (dq + abs(dq) * np.sign(dqd) * beta)


LAWS = {
    1: (dict(law=1, k=81.81, beta=0.88, delta=0.05, nu=0.05), lambda dq, dqd: eq20(dq, dqd, 81.81, 0.88, 0.05, 0.05)),
    2: (dict(law=2, k=30.0, b=1.83), lambda dq, dqd: 30.0 * dq + 1.83 * dqd),
    3: (dict(law=3, k=52.79, beta=0.76), lambda dq, dqd: eq3(dq, dqd, 52.79, 0.76)),
}


def run(controller_fmu, params, inputs):
    """tau after initialization (with inputs[0]) and after each step n (inputs[n] set before it)."""
    c = controller_fmu.instance("ctrl")
    names = ("q_des", "qd_des", "q", "qd")
    try:
        c.initialize(**params, **dict(zip(names, inputs[0])))
        taus = [c.get("tau")]
        for n, u in enumerate(inputs):
            c.set(**dict(zip(names, u)))
            c.step(n * H, H)
            taus.append(c.get("tau"))
    finally:
        c.free()
    return taus


@pytest.mark.parametrize("law", [1, 2, 3])
def test_tau_is_the_law_on_the_inputs_seen_at_the_step_start(controller_fmu, law):
    params, formula = LAWS[law]
    taus = run(controller_fmu, params, INPUTS)
    expected = [formula(INPUTS[0][0] - INPUTS[0][2], INPUTS[0][1] - INPUTS[0][3])]
    expected += [formula(q_des - q, qd_des - qd) for q_des, qd_des, q, qd in INPUTS]
    assert taus == pytest.approx(expected, rel=1e-14, abs=1e-14)


def test_default_parameters_are_table_one_f1(controller_fmu):
    taus = run(controller_fmu, {}, [(0.5, 0.0, 0.1, -0.2)])
    assert taus[0] == pytest.approx(eq20(0.4, 0.2, 52.79, 0.76, 0.314, 0.1), rel=1e-14)


def test_feed_forward_and_saturation(controller_fmu):
    params = dict(law=2, k=30.0, b=1.0, mgl_ff=2.0, tau_max=5.0)
    taus = run(controller_fmu, params, [(0.05, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (1.0, 0.0, -1.0, 0.0)])
    assert taus[1:] == pytest.approx([30.0 * 0.05, max(-5.0, -30.0 + 2.0 * math.sin(1.0)), 5.0], rel=1e-14)


def test_velocity_low_pass_is_the_exact_zoh_discretisation(controller_fmu):
    """With PD k = 0, b = 1 and qd_des = 0, tau = -(filtered qd); compare with scipy's ZOH discretisation."""
    wc = 120.0
    rng = np.random.default_rng(3)
    qd = np.concatenate([[0.7], rng.normal(0.0, 2.0, 199)])
    taus = run(controller_fmu, dict(law=2, k=0.0, b=1.0, wc=wc), [(0.0, 0.0, 0.0, v) for v in qd])
    a = np.array([[0.0, 1.0], [-wc * wc, -math.sqrt(2.0) * wc]])
    ad, bd, cd, dd, _ = cont2discrete((a, np.array([[0.0], [wc * wc]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))),
                                      H, method="zoh")
    _, y, _ = dlsim((ad, bd, cd, dd, H), qd[:, None], x0=np.array([qd[0], 0.0]))
    assert taus[0] == -qd[0]
    assert np.allclose(-np.array(taus[1:]), y[:, 0], rtol=0, atol=1e-12)
