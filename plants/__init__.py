"""Plant models the PHD controller is tested against, each in its own folder (equations, FMU slave, Modelica)."""
