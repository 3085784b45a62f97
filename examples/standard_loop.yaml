# phd-cosim system file: the standard closed loop (what `phd-cosim export-ssp` writes), a unit step on q_des.
# FMU paths are relative to this file: run `phd-cosim build` in the repository root first.
components:
  ctrl:
    fmu: ../build/fmu/PHDController.fmu
    start: {law: 2, k: 30.0, b: 1.83}          # PD (Table I, F.1's PD): k [N.m/rad], b [N.m.s/rad]
  plant:
    fmu: ../build/fmu/ArmPlant.fmu
    start: {J: 0.187}                          # kg.m2
connections:
  - {from: plant.q_meas, to: ctrl.q}
  - {from: plant.qd_meas, to: ctrl.qd}
  - {from: ctrl.tau, to: plant.tau_cmd}
signals:
  ctrl.q_des: {kind: step, time: 0.0, after: 1.0}   # rad
record: [plant.q, plant.qd, plant.tau_act, ctrl.tau]
experiment: {stop_time: 2.0, step: 0.001}
