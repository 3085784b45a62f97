"""Retry a discarded macro step: every component's state is saved before each step; when a component discards its
step (DiscardError), all are rolled back and the step is taken again as 2, 4, ... substeps, at most `depth` halvings."""
from __future__ import annotations

from typing import Callable

from cosim.master.coupling import Coupling
from cosim.errors import ConfigurationError, DiscardError, SimulationError
from cosim.master.fmu_interface import FmuInstance


class DiscardRetry:
    def __init__(self, slaves: list[FmuInstance], coupling: Coupling, depth: int):
        for slave in slaves:
            if not slave.can_save_state:
                raise ConfigurationError(f"discarded steps cannot be retried: component {slave.name!r} cannot get "
                                         "and set its FMU state (canGetAndSetFMUstate is false)")
            if not slave.can_vary_step:  # a retry takes h/2, h/4, ...: a step the FMU says it cannot take
                raise ConfigurationError(f"discarded steps cannot be retried: component {slave.name!r} cannot take "
                                         "steps of another size (canHandleVariableCommunicationStepSize is false or "
                                         "not declared)")
        if any(k != 1 for k in coupling.multiples):
            raise ConfigurationError("discarded steps cannot be retried in a multi-rate system")
        self.slaves, self.coupling, self.depth = slaves, coupling, depth
        self.events: list[dict] = []  # one per retried macro step

    def step(self, take: Callable[[int, float, float, float], None], n: int, t: float, h: float,
             t_end: float) -> None:
        """take(n, t, h, t_end) advances every component from t to t_end = t + h [s] (t_end: the grid's time, for
        what is set after the step); on Discard retry it in 2**level equal substeps."""
        states = [s.get_state() for s in self.slaves]
        try:
            try:
                take(n, t, h, t_end)
                return
            except DiscardError as error:
                first = error
            for level in range(1, self.depth + 1):
                pieces = 2 ** level
                self._restore(states)
                try:
                    for j in range(pieces):
                        end = t_end if j == pieces - 1 else t + (j + 1) * h / pieces
                        take(n, t + j * h / pieces, h / pieces, end)
                except DiscardError:
                    continue
                self.events.append({"event": "retried", "time": t, "step": h, "substeps": pieces,
                                    "reason": str(first)})
                return
            raise SimulationError(f"{first}; still discarded after {self.depth} halvings of the step "
                                  f"({2 ** self.depth} substeps)")
        finally:
            for slave, state in zip(self.slaves, states):
                if not slave.broken:
                    slave.free_state(state)

    def _restore(self, states) -> None:
        for i, (slave, state) in enumerate(zip(self.slaves, states)):
            slave.set_state(state)
            self.coupling.mark_stepped(i)
