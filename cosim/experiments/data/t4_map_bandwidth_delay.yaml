# Design map of T.4 on the hardware-like plant (0.187 kg.m2 arm, 120 rad/s velocity filter, noisy 17-bit
# encoder): PHD (81.81, 0.88) against PD (30, 1.83) over the SEA torque-loop bandwidth and the command delay.
# "stable" = the step response stays within settle.band of the target over the last settle.window seconds of the
# run (the criterion of t4_stability.yaml). A coarse grid, so that `phd-cosim paper` stays quick; a finer one is
# examples/t4_map_bandwidth_delay_fine.yaml.
name: T.4 map bandwidth x delay
kind: sweep
description: stability region and overshoot of T.4's PHD and PD over SEA bandwidth 5-60 Hz and delay 0-10 ms
system: standard_loop
controllers:
  PHD: {law: 1, k: 81.81, beta: 0.88, delta: 0.05, nu: 0.05}
  PD: {law: 2, k: 30.0, b: 1.83}
start_values:
  ctrl: {wc: 120.0}
  plant: {J: 0.187, enc_res: 4.7936899621426287e-05, noise_std: 2.0e-05, seed: 1}
step: {target: 1.0}                  # rad on ctrl.q_des at t = 0
simulation: {stop_time: 5.0, step: 0.001, algorithm: gauss-seidel}
settle: {band: 0.05, window: 1.0}
parameters:
  grid:
    controller: [PHD, PD]
    plant.sea_wn: {values: [5, 10, 15, 20, 25, 30, 40, 60], scale: 6.283185307179586}   # Hz -> rad/s
    plant.sea_delay: [0.0, 0.001, 0.002, 0.004, 0.007, 0.01]                             # s
metrics: [stable, overshoot_pct, settling_time_s, max_abs_torque, energy_J]
figure:
  x: {parameter: plant.sea_wn, label: "SEA torque-loop bandwidth [Hz]", scale: 0.15915494309189535}
  y: {parameter: plant.sea_delay, label: "command delay [ms]", scale: 1000.0}
  operating_point: {plant.sea_wn: 188.49555921538757, plant.sea_delay: 0.001}   # the plant's 30 Hz, 1 ms
  color: overshoot_pct
