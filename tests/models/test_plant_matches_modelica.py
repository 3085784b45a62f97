"""ArmPlant.fmu and plants/ArmPlant/ArmPlant.mo state the same equations: pymoca compiles the Modelica source to a
CasADi model, CVODES integrates it with the same held inputs, and q and tau_act agree within 1e-6."""
import math
from pathlib import Path

import numpy as np
import pytest

from tests.support.plant_runs import run_plant

ca = pytest.importorskip("casadi")
pymoca_api = pytest.importorskip("pymoca.backends.casadi.api")

MODEL_FOLDER = Path(__file__).resolve().parents[2] / "plants" / "ArmPlant"
H, STEPS = 1e-3, 1500
PARAMS = dict(J=0.187, mgl=1.2, b_visc=0.02, sea_wn=188.5, sea_zeta=0.7, sea_delay=0.001, q0=0.3, qd0=-0.5)


@pytest.fixture(scope="module")
def modelica_step():
    """CasADi function (x, u, p) -> x after one interval H, from the pymoca model of ArmPlant.mo."""
    model = pymoca_api.transfer_model(str(MODEL_FOLDER), "ArmPlant",
                                      {"replace_constant_values": True, "replace_parameter_values": False})
    names = lambda variables: [v.symbol.name() for v in variables]  # noqa: E731
    assert names(model.states) == ["q", "qd", "tau_act", "tau_act_rate"]
    assert names(model.inputs) == ["_pymoca_delay_0", "tau_cmd", "tau_dist"]  # delay() becomes an input
    x = ca.vertcat(*[v.symbol for v in model.states])
    unknowns = ca.vertcat(*[v.symbol for v in model.der_states], *[v.symbol for v in model.alg_states])
    u = ca.vertcat(*[v.symbol for v in model.inputs])
    p = ca.vertcat(*[v.symbol for v in model.parameters])
    residual = ca.vertcat(*model.equations)
    # The residuals are linear in the derivatives and the algebraic variable: solve for them.
    solved = -ca.solve(ca.jacobian(residual, unknowns), ca.substitute(residual, unknowns, ca.DM.zeros(unknowns.shape)))
    ode = solved[: x.shape[0]]
    step = ca.integrator("step", "cvodes", {"x": x, "p": ca.vertcat(u, p), "ode": ode}, 0.0, H,
                         {"abstol": 1e-13, "reltol": 1e-12})
    parameter_names = names(model.parameters)
    return step, parameter_names


def run_modelica(modelica_step, tau_cmd, tau_dist):
    step, parameter_names = modelica_step
    delay_steps = round(PARAMS["sea_delay"] / H)
    p = [PARAMS[name] for name in parameter_names]
    x = np.array([PARAMS["q0"], PARAMS["qd0"], 0.0, 0.0])
    rows = [x]
    for n in range(STEPS):
        delayed = tau_cmd(n - delay_steps) if n >= delay_steps else 0.0
        x = np.array(step(x0=x, p=[delayed, tau_cmd(n), tau_dist(n), *p])["xf"]).ravel()
        rows.append(x)
    return np.array(rows)


def chirp(n):
    """3 N.m, 0.5 Hz to 15 Hz linear chirp, held over each step."""
    t = n * H
    return 3.0 * math.sin(2 * math.pi * (0.5 * t + 0.5 * (15.0 - 0.5) / (STEPS * H) * t * t))


@pytest.mark.parametrize("tau_cmd,tau_dist", [
    (lambda n: 1.5, lambda n: 0.0),                        # torque step
    (chirp, lambda n: 0.4 if 500 <= n < 900 else 0.0),     # chirp with a disturbance pulse
], ids=["torque step", "chirp"])
def test_fmu_matches_the_modelica_model(plant_fmu, modelica_step, tau_cmd, tau_dist):
    fmu = run_plant(plant_fmu, PARAMS, STEPS, h=H, tau_cmd=tau_cmd, tau_dist=tau_dist)
    reference = run_modelica(modelica_step, tau_cmd, tau_dist)
    assert np.ptp(reference[:, 0]) > 0.1 and np.ptp(reference[:, 2]) > 1.0  # the arm and actuator really move
    assert np.max(np.abs(fmu["q"] - reference[:, 0])) < 1e-6
    assert np.max(np.abs(fmu["tau_act"] - reference[:, 2])) < 1e-6
