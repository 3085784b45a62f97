# Step tests T.1-T.3 of the paper (Fig. 5): PHD matched to PD at the nominal inertia, then both on lighter and
# heavier loads. Ideal actuator, exact encoder: the near-ideal simulation of Sec. IV-C.
name: T.1-T.3
kind: step
description: PHD (eqs. 12-13 at 50 kg.m2) against PD on 15, 50 and 300 kg.m2, ideal actuator
nominal_inertia: 50.0          # kg.m2, where PHD is matched to PD
inertias: [15.0, 50.0, 300.0]  # kg.m2
target: 1.0                    # rad, step on q_des at t = 0
simulation: {step: 0.001, stop_time: 10.0, algorithm: gauss-seidel}
plant: {sea_wn: 0.0, sea_delay: 0.0}
controller: {}
cases:
  - name: T.1
    pd: {k: 1000.0, b: 89.44}
    phd: {match_pd: true, delta: 0.003, nu: 0.001}
    printed: {k: 1288.0, beta: 0.57}
  - name: T.2
    pd: {k: 1000.0, b: 178.89}
    phd: {match_pd: true, delta: 0.003, nu: 0.001}
    printed: {k: 2727.0, beta: 0.88}
  - name: T.3
    pd: {k: 1000.0, b: 268.33}
    phd: {match_pd: true, delta: 0.003, nu: 0.001}
    printed: {k: 10770.0, beta: 0.98}
