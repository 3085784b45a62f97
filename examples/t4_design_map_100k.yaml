# The 10^5-run design map of T.4 on the hardware-like plant (120 rad/s velocity filter, noisy 17-bit encoder):
# PHD (81.81, 0.88) over the SEA torque-loop bandwidth (plant.sea_wn) x the command delay (plant.sea_delay) x the
# arm's inertia (plant.J), 50 x 40 x 50 = 100,000 one-second runs. "stable" = the step response stays within
# settle.band (30 %) of the target over the last settle.window (0.2 s) of the run: a loop that settles to 5 %
# within 1-3.5 s passes, a diverging one does not (on a 4 x 3 x 3 probe grid it split the runs as the 5 % band over
# the last second of 5 s runs does). It has no `figure:` (a sweep's figure
# is one heat map over two grid axes, and this grid has three): benchmarks/bench_design_map.py runs it and draws
# overshoot over bandwidth x delay at a few inertias.
# phd-cosim sweep examples/t4_design_map_100k.yaml [--scheduler tcp://HOST:8786]
# python benchmarks/bench_design_map.py [--runs 100000] [--out out/design_map]
name: T.4 design map bandwidth x delay x inertia (10^5 runs)
kind: sweep
description: stability region and overshoot of T.4's PHD over SEA bandwidth 5-60 Hz, delay 0-10 ms, inertia 0.1-2 kg.m2
system: standard_loop
start_values:
  ctrl: {law: 1, k: 81.81, beta: 0.88, delta: 0.05, nu: 0.05, wc: 120.0}
  plant: {enc_res: 4.7936899621426287e-05, noise_std: 2.0e-05, seed: 1}
step: {target: 1.0}                  # rad on ctrl.q_des at t = 0
simulation: {stop_time: 1.0, step: 0.001, algorithm: gauss-seidel}
settle: {band: 0.3, window: 0.2}     # a 1 s run: within 30 % of the target over its last 0.2 s (diverging loops leave it)
parameters:
  grid:                              # the first varies slowest
    plant.J: {logspace: {from: 0.1, to: 2.0, count: 50}}                                    # kg.m2
    plant.sea_delay: {linspace: {from: 0.0, to: 0.01, count: 40}}                           # s
    plant.sea_wn: {linspace: {from: 5.0, to: 60.0, count: 50}, scale: 6.283185307179586}   # Hz -> rad/s
metrics: [stable, overshoot_pct]
