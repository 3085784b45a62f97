"""The adapters from FMI to the master: FMU files opened and checked once (files), FMI 2.0 co-simulation (fmi2_cs).
These are the only modules of the master that name an FMI function."""
