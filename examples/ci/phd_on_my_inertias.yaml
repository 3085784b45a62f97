# PHDController.fmu on your own loads: PHD gains matched (eqs. 12-13) to the PD controller you tuned at your
# nominal inertia, then both on the lightest and heaviest load you expect. Edit the numbers marked "yours".
# The checks fail the CI job when PHD's overshoot leaves eq. (6)'s prediction, stops being the same on every load,
# or depends on the step size; and when a torque or settling requirement is missed.
name: my joint
kind: step
description: PHD matched to our PD (40, 2.4) at 0.3 kg.m2, on 0.2 to 1.2 kg.m2
nominal_inertia: 0.3               # kg.m2, yours: where PD was tuned
inertias: [0.2, 0.3, 0.6, 1.2]     # kg.m2, yours: the loads the joint sees
target: 0.5                        # rad, step on q_des at t = 0
simulation: {step: 0.0002, stop_time: 3.0, algorithm: gauss-seidel}
plant: {sea_wn: 0.0, sea_delay: 0.0}   # ideal actuator; give your SEA (sea_wn [rad/s], sea_delay [s]) to check it
controller: {tau_max: 0.0}         # N.m, 0 = no limit
cases:
  - name: matched
    pd: {k: 40.0, b: 2.4}          # yours: N.m/rad, N.m.s/rad
    phd: {match_pd: true, delta: 0.01, nu: 0.01}
    expect:
      # eq. (6) with beta from eq. (12): 31.3 % on every load; delta, nu and the sampling, which eq. (6) leaves out,
      # add less than a point here
      - {name: PHD overshoot is eq. (6), metric: overshoot_pct, where: {controller: PHD}, near: predicted, tol: 2.0}
      - {name: PHD overshoot is step-converged, metric: overshoot_pct, where: {controller: PHD}, converged: 0.1}
      - {name: PHD overshoot is the same on every load, metric: overshoot_pct, where: {controller: PHD},
         spread: {max: 2.0}}
      - {name: PHD spreads less than PD, metric: overshoot_pct, spread_ratio: {of: [PHD, PD], max: 0.2}}
      - {name: PHD settles, where: {controller: PHD}, stable: true}
      # at the step PHD's torque is its spring's, k_PHD * 0.5 rad = 42.4 N.m (eq. 20 at zero velocity; k_PHD from
      # eq. 13): yours is the motor's peak
      - {name: torque stays within the motor's peak, metric: max_torque, where: {controller: PHD}, max: 50.0}
