"""ArmPlant: 1-DOF arm with gravity, series-elastic-actuator torque lag with delay, and an encoder."""
