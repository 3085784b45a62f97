"""Sources of PHDController.fmu: the control laws (phd_law), the pythonfmu slave and the FMU builder."""
