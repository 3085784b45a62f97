# phd-cosim system file: the standard closed loop with the plant as a model-exchange component: the master
# integrates ArmPlant_native.fmu's ModelExchange interface itself (README "Model exchange"); the controller stays
# co-simulation. FMU paths are relative to this file: run `phd-cosim build --native` in the repository root first.
components:
  ctrl:
    fmu: ../build/fmu/PHDController_native.fmu
    start: {law: 2, k: 30.0, b: 1.83}          # PD (Table I, F.1's PD): k [N.m/rad], b [N.m.s/rad]
  plant:
    fmu: ../build/fmu/ArmPlant_native.fmu
    interface: model-exchange                  # the FMU has both interfaces: take model exchange
    start: {J: 0.187}                          # kg.m2
connections:
  - {from: plant.q_meas, to: ctrl.q}
  - {from: plant.qd_meas, to: ctrl.qd}
  - {from: ctrl.tau, to: plant.tau_cmd}
signals:
  ctrl.q_des: {kind: step, time: 0.0, after: 1.0}   # rad
record: [plant.q, plant.qd, plant.tau_act, ctrl.tau]
# dopri5 (Runge-Kutta 5(4): no restart cost at the controller's new torque each step) at rtol 1e-8; `solver: cvode`
# for stiff plants; `solver: rk4` with `rk4_step` = the plant's substep equals the CS plant bit for bit
experiment: {stop_time: 2.0, step: 0.001, solver: dopri5, rtol: 1.0e-8}
