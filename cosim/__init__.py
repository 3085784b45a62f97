"""phd-cosim: co-simulation of the PHD impedance controller FMU with a 1-DOF arm plant FMU."""
__version__ = "0.1.0"
