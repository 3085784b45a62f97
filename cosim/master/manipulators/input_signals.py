"""Drive unconnected inputs from external signals, evaluated at the start of each macro step and held over it."""
from __future__ import annotations

from cosim.errors import ConfigurationError
from cosim.master.fmu_interface import FmuInstance
from cosim.master.system import split_name


class InputSignals:
    def __init__(self, slaves: list[FmuInstance], signals: dict, connected_inputs: set[str]):
        by_name = {s.name: s for s in slaves}
        groups: dict[str, list] = {}
        for target, signal in signals.items():
            component, variable = split_name(target)
            if component not in by_name:
                raise ConfigurationError(f"signal on {target}: no component named {component!r}")
            if target in connected_inputs:
                raise ConfigurationError(f"input {target} has both a connection and a signal")
            by_name[component].variable(variable, "input")
            groups.setdefault(component, []).append((variable, signal))
        index = {s.name: i for i, s in enumerate(slaves)}
        self._groups = [(index[c], by_name[c].reals_in([v for v, _ in pairs]), [s for _, s in pairs])
                        for c, pairs in groups.items()]

    @property
    def drives(self) -> list[tuple]:
        """Per driven component: (its index, the Reals writer of its driven inputs, their signals, functions of
        t [s]), in the order apply() sets them."""
        return list(self._groups)

    def __bool__(self) -> bool:
        return bool(self._groups)

    def apply(self, t: float, coupling) -> None:
        """Set every driven input to its signal's value at t [s]; the component's outputs may follow at once."""
        for i, access, signals in self._groups:
            access.set([signal(t) for signal in signals])
            coupling.mark_stepped(i)
