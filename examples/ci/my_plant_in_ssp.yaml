# Your own plant FMU, coupled to PHDController.fmu in an SSP (my_loop.ssp beside this file: see README.md here for
# how to make one), driven by a step on the controller's set-point at t = 0.1 s. SSP cannot express the step:
# here the master applies it, and for --host ecos/libcosim it travels as SignalSource.fmu.
name: my plant
kind: system
description: PHD on our plant FMU, step of 0.3 rad at 0.1 s
ssp: my_loop.ssp                    # relative to this file
set: {ctrl.k: 60.0, ctrl.beta: 0.9, ctrl.delta: 0.01, ctrl.nu: 0.01}   # over the SSP's start values
signals:
  ctrl.q_des: {kind: step, time: 0.1, after: 0.3}
simulation: {step: 0.001, stop_time: 3.0, algorithm: gauss-seidel}
response: {variable: plant.q, target: 0.3, torque: ctrl.tau}   # the step response measured, and the torque
expect:
  - {name: overshoot below 30 %, metric: overshoot_pct, min: 0.0, max: 30.0}
  - {name: settles within 2 s, metric: settling_time_s, max: 2.0}
  - {name: settles, stable: true}
  - {name: final error below 5 mrad, metric: final_error, max: 0.005}
  - {name: overshoot does not depend on the step, metric: overshoot_pct, converged: 0.1}
  - {name: every host gives the same response, hosts_agree: 1.0e-9}
