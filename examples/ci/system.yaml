# phd-cosim system file: PHDController.fmu and your plant FMU in the standard loop; `phd-cosim ssp system.yaml
# --out scenarios/my_loop.ssp` makes the SSP that my_plant_in_ssp.yaml checks (docs/ci.md, "From an empty folder").
# The scenario file names the components: ctrl and plant here, whatever your FMUs are called.
# Your plant FMU needs the input tau_cmd [N.m] and the outputs q_meas [rad], qd_meas [rad/s] (and q, the response).
components:
  ctrl: {fmu: fmus/PHDController.fmu, start: {law: 1}}   # law 1: PHD, eq. (20); gains set by the scenario
  plant: {fmu: MyPlant.fmu}
connections:
  - {from: plant.q_meas, to: ctrl.q}
  - {from: plant.qd_meas, to: ctrl.qd}
  - {from: ctrl.tau, to: plant.tau_cmd}
