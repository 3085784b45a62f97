# How much actuator lag T.4 tolerates (Sec. VI: PHD is the more delay-sensitive): the lowest torque-loop
# bandwidth and the largest command delay at which each controller still settles after the step, the other
# actuator parameter at its default (30 Hz, 1 ms). Found by bisection; "settles" = |q - target| stays within
# `band` of the step over the last `window` seconds of the run.
name: T.4 stability
kind: stability
description: lowest SEA bandwidth and largest delay at which T.4's PHD and PD settle on the 0.187 kg.m2 arm
inertia: 0.187
target: 1.0
simulation: {step: 0.001, stop_time: 5.0, algorithm: gauss-seidel}
settle: {band: 0.05, window: 1.0}
plant: {enc_res: 4.7936899621426287e-05, noise_std: 2.0e-05, seed: 1}
controller: {wc: 120.0}
controllers:
  PHD: {law: 1, k: 81.81, beta: 0.88, delta: 0.05, nu: 0.05}
  PD: {law: 2, k: 30.0, b: 1.83}
bandwidth_hz: {low: 1.0, high: 60.0, iterations: 8}   # searched with sea_delay at its default
delay_s: {low: 0.0, high: 0.06, iterations: 8}        # searched with sea_wn at its default
expect:                                               # Sec. VI: PHD is the more lag-sensitive controller
  - {name: PHD tolerates less delay than PD, where: {controller: PHD}, metric: largest_delay_s, max: {run: PD}}
  - {name: PHD needs a faster torque loop than PD, where: {controller: PHD}, metric: lowest_bandwidth_hz,
     min: {run: PD}}
