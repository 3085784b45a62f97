# Your own plant FMU, coupled to PHDController.fmu in an SSP (my_loop.ssp beside this file, made from system.yaml
# by `phd-cosim ssp system.yaml --out my_loop.ssp`), driven by a step on the controller's set-point at t = 0.1 s.
# Components are named as in system.yaml: ctrl (PHDController.fmu) and plant (yours); rename them here if yours
# differ. The step is the scenario's: the master applies it, and for --host ecos/libcosim it travels as
# SignalSource.fmu. The shipped my_loop.ssp holds the project's ArmPlant.fmu as "your plant" (30 Hz series-elastic
# torque loop, 1 ms delay, J = 0.187 kg.m2), on which every bound below holds with room to spare.
name: my plant
kind: system
description: PHD on our plant FMU, step of 0.3 rad at 0.1 s
ssp: my_loop.ssp                    # relative to this file
set: {ctrl.k: 60.0, ctrl.beta: 0.9, ctrl.delta: 0.01, ctrl.nu: 0.01}   # over the SSP's start values
signals:
  ctrl.q_des: {kind: step, time: 0.1, after: 0.3}
simulation: {step: 0.0002, stop_time: 3.0, algorithm: gauss-seidel}    # 0.2 ms: see the step-convergence check
response: {variable: plant.q, target: 0.3, torque: ctrl.tau}   # the step response measured, and the torque
expect:
  # eq. (6): 100 sqrt((1 - 0.9) / (1 + 0.9)) = 22.9 % on an ideal actuator; an actuator's lag and delay add to it
  # (ArmPlant's: 29.9 %), so the requirement leaves room for them
  - {name: overshoot below 40 %, metric: overshoot_pct, min: 0.0, max: 40.0}
  - {name: settles within 2 s, metric: settling_time_s, max: 2.0}
  - {name: settles, stable: true}
  - {name: final error below 5 mrad, metric: final_error, max: 0.005}
  # the controller is sampled at the step: at 1 ms halving the step moves ArmPlant's overshoot by 0.25 points,
  # at 0.2 ms by 0.05
  - {name: overshoot does not depend on the step, metric: overshoot_pct, converged: 0.1}
  - {name: every host gives the same response, hosts_agree: 1.0e-9}
