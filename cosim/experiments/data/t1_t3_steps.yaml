# Step tests T.1-T.3 of the paper (Fig. 5): PHD matched to PD at the nominal inertia, then both on lighter and
# heavier loads. Ideal actuator, exact encoder: the near-ideal simulation of Sec. IV-C.
name: T.1-T.3
kind: step
description: PHD (eqs. 12-13 at 50 kg.m2) against PD on 15, 50 and 300 kg.m2, ideal actuator
nominal_inertia: 50.0          # kg.m2, where PHD is matched to PD
inertias: [15.0, 50.0, 300.0]  # kg.m2
target: 1.0                    # rad, step on q_des at t = 0
# 0.2 ms: halving it changes every PHD overshoot by less than 0.05 points (the converged: checks below)
simulation: {step: 0.0002, stop_time: 5.0, algorithm: gauss-seidel}
plant: {sea_wn: 0.0, sea_delay: 0.0}
controller: {}
cases:
  - name: T.1
    pd: {k: 1000.0, b: 89.44}
    phd: {match_pd: true, delta: 0.003, nu: 0.001}
    printed: {k: 1288.0, beta: 0.57}
    expect:
      - {name: PHD overshoot is eq. (6), metric: overshoot_pct, where: {controller: PHD}, near: predicted, tol: 2.0}
      - {name: PHD overshoot is step-converged, metric: overshoot_pct, where: {controller: PHD}, converged: 0.05}
      - {name: PHD overshoot is inertia invariant, metric: overshoot_pct, where: {controller: PHD}, spread: {max: 1.5}}
      - {name: matched PHD and PD agree at the nominal inertia, metric: overshoot_pct, where: {inertia: 50.0},
         spread: {max: 1.0}}
      - {name: PD overshoot spreads with the inertia, metric: overshoot_pct, where: {controller: PD},
         spread: {min: 40.0}}
  - name: T.2
    pd: {k: 1000.0, b: 178.89}
    phd: {match_pd: true, delta: 0.003, nu: 0.001}
    printed: {k: 2727.0, beta: 0.88}
    expect:
      - {name: PHD overshoot is eq. (6), metric: overshoot_pct, where: {controller: PHD}, near: predicted, tol: 2.0}
      - {name: PHD overshoot is step-converged, metric: overshoot_pct, where: {controller: PHD}, converged: 0.05}
      - {name: PHD overshoot is inertia invariant, metric: overshoot_pct, where: {controller: PHD}, spread: {max: 1.5}}
      - {name: matched PHD and PD agree at the nominal inertia, metric: overshoot_pct, where: {inertia: 50.0},
         spread: {max: 1.0}}
  - name: T.3
    pd: {k: 1000.0, b: 268.33}
    phd: {match_pd: true, delta: 0.003, nu: 0.001}
    printed: {k: 10770.0, beta: 0.98}
    expect:
      - {name: PHD overshoot is eq. (6), metric: overshoot_pct, where: {controller: PHD}, near: predicted, tol: 2.0}
      - {name: PHD overshoot is step-converged, metric: overshoot_pct, where: {controller: PHD}, converged: 0.05}
      - {name: PHD overshoot is inertia invariant, metric: overshoot_pct, where: {controller: PHD}, spread: {max: 1.5}}
      - {name: matched PHD and PD agree at the nominal inertia, metric: overshoot_pct, where: {inertia: 50.0},
         spread: {max: 1.0}}
expect:                        # every case (the cases' own expect: blocks add theirs)
  - {name: PD overshoot is eq. (11), metric: overshoot_pct, where: {controller: PD, inertia: [50.0, 300.0]},
     near: predicted, tol: 0.5}
  - {name: PD overshoot grows with the inertia, metric: overshoot_pct, where: {controller: PD}, monotonic: increasing}
