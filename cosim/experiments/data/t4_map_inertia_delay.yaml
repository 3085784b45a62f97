# Design map of T.4 on the hardware-like plant (30 Hz SEA torque loop, 120 rad/s velocity filter, noisy 17-bit
# encoder): PHD (81.81, 0.88) against PD (30, 1.83) over the arm's inertia and the command delay. "stable" = the
# step response stays within settle.band of the target over the last settle.window seconds of the run (the
# criterion of t4_stability.yaml). A coarse grid for `phd-cosim paper`; a finer one is
# examples/t4_map_inertia_delay_fine.yaml.
name: T.4 map inertia x delay
kind: sweep
description: stability region and overshoot of T.4's PHD and PD over arm inertia 0.1-2 kg.m2 and delay 0-10 ms
system: standard_loop
controllers:
  PHD: {law: 1, k: 81.81, beta: 0.88, delta: 0.05, nu: 0.05}
  PD: {law: 2, k: 30.0, b: 1.83}
start_values:
  ctrl: {wc: 120.0}
  plant: {enc_res: 4.7936899621426287e-05, noise_std: 2.0e-05, seed: 1}
step: {target: 1.0}
simulation: {stop_time: 5.0, step: 0.001, algorithm: gauss-seidel}
settle: {band: 0.05, window: 1.0}
parameters:
  grid:
    controller: [PHD, PD]
    plant.J: [0.1, 0.187, 0.35, 0.7, 1.2, 2.0]                             # kg.m2
    plant.sea_delay: [0.0, 0.001, 0.002, 0.004, 0.007, 0.01]              # s
metrics: [stable, overshoot_pct, settling_time_s, max_abs_torque, energy_J]
figure:
  x: {parameter: plant.J, label: "arm inertia [kg.m2]", log: true}
  y: {parameter: plant.sea_delay, label: "command delay [ms]", scale: 1000.0}
  operating_point: {plant.J: 0.187, plant.sea_delay: 0.001}   # the paper's arm, the plant's 1 ms
  color: overshoot_pct
