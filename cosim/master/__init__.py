"""The co-simulation master: systems of FMUs, the FMI adapters behind one interface, coupling and dependencies,
the time grid, signals, algorithms, rollback, observers, manipulators, execution and the compiled loop.
It knows FMI, variables, connections and time; it never mentions PHD. Imports cosim.platform only."""
