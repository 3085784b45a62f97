# T.4 on a hardware-like plant (Fig. 6): series-elastic actuator torque loop (30 Hz, zeta 0.7, 1 ms delay),
# 1 ms controller period, 120 rad/s velocity low-pass, a 17-bit encoder with noise; the paper's 0.187 kg.m2 arm
# and 5.36 times that.
name: T.4
kind: step
description: PHD (81.81, 0.88, 0.05, 0.05) against PD (30, 1.83), hardware-like plant, two inertias 5.36x apart
nominal_inertia: 0.174        # kg.m2: where (81.81, 0.88) matches PD (30, 1.83): eq. (12) gives beta = 0.88 there
inertias: [0.187, 1.00232]    # kg.m2: the arm and 5.36 x the arm
target: 1.0
simulation: {step: 0.001, stop_time: 5.0, algorithm: gauss-seidel}
plant: {enc_res: 4.7936899621426287e-05, noise_std: 2.0e-05, seed: 1}   # 2 pi / 2^17 rad
controller: {wc: 120.0}
cases:
  - name: T.4
    pd: {k: 30.0, b: 1.83}
    phd: {k: 81.81, beta: 0.88, delta: 0.05, nu: 0.05}
    printed: {k: 81.81, beta: 0.88}
expect:
  - {name: both controllers settle on the hardware-like plant, stable: true}
  - {name: PHD overshoot spreads less than PD's, metric: overshoot_pct, spread_ratio: {of: [PHD, PD], max: 0.5}}
