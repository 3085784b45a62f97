within ;
model ArmPlant
  "1-DOF arm with gravity and viscous friction, driven through a series-elastic actuator's delayed 2nd-order torque loop"
  // Same names, units and equations as ArmPlant.fmu (see readme.md); no Modelica Standard Library needed.
  parameter Real J(unit = "kg.m2", min = 0) = 0.187 "Arm inertia about the joint";
  parameter Real mgl(unit = "N.m") = 0 "Gravity torque amplitude, tau_g = -mgl*sin(q)";
  parameter Real b_visc(unit = "N.m.s/rad", min = 0) = 0 "Viscous joint friction";
  parameter Real sea_wn(unit = "rad/s", min = 0) = 188.5 "Natural frequency of the actuator torque loop (30 Hz)";
  parameter Real sea_zeta(unit = "1", min = 0) = 0.7 "Damping ratio of the actuator torque loop";
  parameter Real sea_delay(unit = "s", min = 0) = 0.001 "Transport delay of the torque command";
  parameter Real q0(unit = "rad") = 0 "Initial joint angle";
  parameter Real qd0(unit = "rad/s") = 0 "Initial joint velocity";
  input Real tau_cmd(unit = "N.m") "Torque command to the actuator";
  input Real tau_dist(unit = "N.m") "External disturbance torque on the arm";
  output Real q(unit = "rad", start = q0, fixed = true) "Joint angle (0 = hanging down)";
  output Real qd(unit = "rad/s", start = qd0, fixed = true) "Joint velocity";
  output Real tau_act(unit = "N.m", start = 0, fixed = true) "Torque the actuator applies to the arm";
  Real tau_act_rate(unit = "N.m/s", start = 0, fixed = true) "Rate of change of tau_act";
  Real tau_delayed(unit = "N.m") "Torque command delayed by sea_delay";
equation
  tau_delayed = delay(tau_cmd, sea_delay);
  der(q) = qd;
  J * der(qd) = tau_act + tau_dist - mgl * sin(q) - b_visc * qd;
  der(tau_act) = tau_act_rate;
  der(tau_act_rate) = sea_wn ^ 2 * (tau_delayed - tau_act) - 2 * sea_zeta * sea_wn * tau_act_rate;
end ArmPlant;
