# phd-cosim system file: three FMUs. The PHD controller (Table I, F.1) holds the arm at 0.5 rad while a
# LoadDisturbance FMU pushes on it through the plant's tau_dist input, scaled by a connection gain.
# Run `phd-cosim build` and `python examples/build_disturbance.py` in the repository root first.
components:
  ctrl:
    fmu: ../build/fmu/PHDController.fmu
    start: {law: 1, k: 52.79, beta: 0.76, delta: 0.314, nu: 0.1}
  plant:
    fmu: ../build/fmu/ArmPlant.fmu
    start: {J: 0.187, mgl: 0.0}
  load:
    fmu: ../build/fmu/LoadDisturbance.fmu
    start: {amplitude: 1.0, omega: 12.566370614359172, t_on: 1.0}   # N.m, rad/s (2 Hz), s
connections:
  - {from: plant.q_meas, to: ctrl.q}
  - {from: plant.qd_meas, to: ctrl.qd}
  - {from: ctrl.tau, to: plant.tau_cmd}
  - {from: load.tau, to: plant.tau_dist, gain: 2.0}              # tau_dist = 2 * load.tau
signals:
  ctrl.q_des: {kind: step, time: 0.0, after: 0.5}
record: [plant.q, ctrl.tau, plant.tau_dist, load.tau]
experiment: {stop_time: 3.0, step: 0.001, algorithm: gauss-seidel, output_interval: 0.01}
