"""File formats around the in-memory System: SSP 1.0, system files, signals files, YAML, result tables, what a
file contains (inspection) and plots of results. Imports the master and the platform."""
