# Frequency response of F.1 (Fig. 7) as the impedance Z = external torque / q [N.m/rad], against the complex
# stiffness model eq. (24), Z = -m w^2 + k (1 + 2j beta / pi).
name: F.1
kind: frequency
description: F.1 impedance with position and torque as input, ideal and hardware-like plants, against eq. (24)
controller: {law: 1, k: 52.79, beta: 0.76, delta: 0.314, nu: 0.1}
inertia: 0.187
position_input:          # q prescribed as a cos(w t); Z from the first harmonic (single-period phasor transform)
  amplitude: 0.2         # rad
  omegas: {from: 4.0, to: 40.0, count: 13}   # rad/s, log-spaced
  samples_per_period: 10000
  periods: 1
torque_input:            # chirp disturbance torque on the closed loop, q_des = 0; Z = 1 / H1(q / tau_dist)
  amplitude: 4.0         # N.m
  omega0: 4.0            # rad/s
  omega1: 40.0
  duration: 90.0         # s
  step: 0.001
  nperseg: 16384
  band: {from: 4.4, to: 38.0}   # rad/s: inside the sweep, clear of its ends
  ideal_plant: {sea_wn: 0.0, sea_delay: 0.0}
  hardware_plant: {enc_res: 4.7936899621426287e-05, noise_std: 2.0e-05, seed: 2}
  hardware_controller: {wc: 120.0}
expect:
  - {name: the ideal law with position input is eq. (24), where: {input: position_input_ideal},
     metric: max_relative_error, max: 1.0e-3}
  - {name: torque input identification is coherent, where: {input: torque_input}, metric: median_coherence,
     min: 0.95}
