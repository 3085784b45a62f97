"""How the initial values reach the inputs before the first step, and when each component leaves initialization
mode (after start values and signals at t0 are set, cosim.master.execution). Two data flows, one per kind of
algorithm (cosim.master.algorithms):

- `leave_in_dependency_order` (gauss-seidel, jacobi-exchange-before-step): each component leaves initialization
  after the sources its initial outputs depend on, its inputs set from their values after they left; so an output
  that a component computes on leaving initialization (a controller's first torque) reaches the next component
  before its first step, through any chain of direct feedthrough.
- `leave_together` (jacobi-exchange-after-step, as ecos and libcosim): the initial values are propagated while
  every component is still in initialization mode, then all leave it, then the inputs are exchanged once (every
  connected output read before any input is set); a value computed on leaving initialization thus reaches the first
  component downstream before the first step, and one hop further per step.

Components that may depend on each other in initialization are solved together by fixed-point iteration
(`solve_initial_loop`) in both.
"""
from __future__ import annotations

from cosim.errors import SimulationError
from cosim.master.coupling import Coupling

LOOP_RTOL, LOOP_ATOL, LOOP_SWEEPS = 1e-12, 1e-14, 100  # fixed-point iteration of initial loops


def is_loop(coupling: Coupling, group: list[int]) -> bool:
    return len(group) > 1 or any(w.source == w.target == group[0] for w in coupling.wires)


def leave_in_dependency_order(coupling: Coupling) -> None:
    """Each group of coupling.init_groups (a loop first solved in initialization mode) gets its inputs from the
    components before it, which have left initialization, and leaves it, one component after the other."""
    for group in coupling.init_groups:
        if is_loop(coupling, group):
            solve_initial_loop(coupling, group)
        for i in group:
            coupling.pull(i)
            coupling.slaves[i].exit_initialization()
            coupling.mark_stepped(i)


def leave_together(coupling: Coupling) -> None:
    """Propagate the initial values with every component in initialization mode, then let all leave it (in
    init_groups' order; none reads another there). The caller exchanges the inputs afterwards."""
    for group in coupling.init_groups:
        if is_loop(coupling, group):
            solve_initial_loop(coupling, group)
        for i in group:
            coupling.pull(i)
    for i in coupling.init_order:
        coupling.slaves[i].exit_initialization()
        coupling.mark_stepped(i)


def solve_initial_loop(coupling: Coupling, group: list[int]) -> None:
    """Fixed-point iteration in initialization mode over a strongly connected group of components: set their
    inputs, get their outputs, until no value changes by more than LOOP_RTOL relative or LOOP_ATOL absolute,
    at most LOOP_SWEEPS sweeps; SimulationError names the connections of the loop and the last change."""
    previous = coupling.published_values(group)
    change = float("nan")
    for _ in range(LOOP_SWEEPS):
        for i in group:
            coupling.pull(i)
        values = coupling.published_values(group)
        changes = [abs(a - b) for a, b in zip(values, previous)]
        if all(d <= max(LOOP_ATOL, LOOP_RTOL * abs(a)) for d, a in zip(changes, values)):
            return
        change, previous = max(changes), values
    raise SimulationError(f"initialization of the loop {coupling.loop_variables(group)} did not converge in "
                          f"{LOOP_SWEEPS} sweeps (relative {LOOP_RTOL:g}, absolute {LOOP_ATOL:g}): the last sweep "
                          f"changed a value by {change!r}")
