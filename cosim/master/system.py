"""The in-memory description of a co-simulation system: components, connections, what to record.

Names are `component.variable`. The master knows FMUs, variables, connections and time, never what they model.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

INTERFACES = (None, "co-simulation", "model-exchange")  # Component.interface (None: as the FMU has them)


@dataclass(frozen=True)
class Component:
    """One FMU instance: `name` is the instance name, `start_values` maps variable name -> value set before init.

    step_multiple = k makes the component step every k-th macro step with a step of k macro steps (multi-rate).
    interface: which interface of the FMU runs, 'co-simulation' or 'model-exchange' (the master integrates its
    states, the model-exchange adapter of cosim.master.fmi); None: co-simulation when the FMU has it, else model
    exchange.
    event_mode: an FMI 3.0 co-simulation FMU that declares hasEventMode runs with Event Mode (eventModeUsed = true:
    the time events it announces by nextEventTime and the events its steps ask for are handled by the master,
    cosim.master.event_points); False: as FMPy runs it, without. FMUs with clocks always run with Event Mode.
    """

    name: str
    fmu: Path
    start_values: dict = field(default_factory=dict)
    step_multiple: int = 1
    interface: str | None = None
    event_mode: bool = False

    def __post_init__(self):
        object.__setattr__(self, "fmu", Path(os.fspath(self.fmu)))
        if not self.name or "." in self.name or not self.name.replace(" ", "x").isprintable():
            # an FMI instance name (a C string) and a column prefix: no control character, line break or surrogate
            raise ValueError(f"component name {self.name!r} is not allowed; it must be non-empty printable text "
                             "(no control characters or line breaks) without '.'")
        if self.interface not in INTERFACES:
            raise ValueError(f"component {self.name}: interface = {self.interface!r} is not known; choose one of "
                             f"{', '.join(i for i in INTERFACES if i)}")
        if not isinstance(self.event_mode, bool):
            raise ValueError(f"component {self.name}: event_mode = {self.event_mode!r} is not allowed; it must be "
                             "true or false")
        if not (isinstance(self.step_multiple, int) and self.step_multiple >= 1):
            raise ValueError(f"component {self.name}: step_multiple = {self.step_multiple!r} is not allowed; "
                             "it must be an integer >= 1")


@dataclass(frozen=True)
class Connection:
    """target input := gain * source output + offset, both named `component.variable`."""

    source: str
    target: str
    gain: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class System:
    """Components, connections output -> input, external signals on inputs ('comp.input' -> signal, see
    cosim.master.signals) and the variables to record (empty: every output of type Real, Integer, Enumeration or
    Boolean)."""

    components: tuple
    connections: tuple = ()
    record: tuple = ()
    signals: dict = field(default_factory=dict)


def split_name(qualified: str) -> tuple[str, str]:
    """'comp.var.sub' -> ('comp', 'var.sub')."""
    component, dot, variable = qualified.partition(".")
    if not dot or not variable:
        raise ValueError(f"variable name {qualified!r} is not of the form component.variable")
    return component, variable
