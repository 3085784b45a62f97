"""Platform: what the layers above stand on. Workarounds for pythonfmu 0.7.0 and fmpy (kept here, in one place),
zip archives from others, atomic output files and temporary folders, signals, interrupts and worker processes.
Imports nothing of cosim but the error types."""
