"""Drive unconnected inputs from external signals, evaluated at the start of each macro step and held over it.

Real inputs are set with their component's Reals writer; Integer/Enumeration and Boolean inputs with its discrete
writers (cosim.master.discrete_signals: the values they take, checked at every call)."""
from __future__ import annotations

from cosim.errors import ConfigurationError
from cosim.master.discrete_signals import DISCRETE_TYPES, discrete_value, signal_problem
from cosim.master.fmu_interface import FmuInstance
from cosim.master.system import split_name
from cosim.platform.wording import article


class InputSignals:
    def __init__(self, slaves: list[FmuInstance], signals: dict, connected_inputs: set[str]):
        by_name = {s.name: s for s in slaves}
        groups: dict[tuple[str, str], list] = {}
        for target, signal in signals.items():
            component, variable = split_name(target)
            if component not in by_name:
                raise ConfigurationError(f"signal on {target}: no component named {component!r}")
            if target in connected_inputs:
                raise ConfigurationError(f"input {target} has both a connection and a signal")
            v = by_name[component].variable(variable, "input")
            if v.type not in ("Real",) + DISCRETE_TYPES:
                raise ConfigurationError(f"signal on {target}: it is {article(v.type)} input; signals drive Real, Integer, "
                                         "Enumeration and Boolean inputs")
            kind = v.type if v.type in ("Real", "Boolean") else "Integer"
            problem = signal_problem(signal, v.type) if kind != "Real" else None
            if problem:
                raise ConfigurationError(f"signal on {target}: {problem}")
            groups.setdefault((component, kind), []).append((variable, signal, v.type))
        index = {s.name: i for i, s in enumerate(slaves)}
        self._groups = [(index[c], by_name[c].reals_in([v for v, _, _ in pairs]), [s for _, s, _ in pairs])
                        for (c, kind), pairs in groups.items() if kind == "Real"]
        self._real_targets = [[f"{c}.{v}" for v, _, _ in pairs]
                              for (c, kind), pairs in groups.items() if kind == "Real"]
        self._discrete = [(index[c], by_name[c].discretes_in([v for v, _, _ in pairs]),
                           [(f"{c}.{v}", s, t) for v, s, t in pairs])
                          for (c, kind), pairs in groups.items() if kind != "Real"]

    def replace_signals(self, signals: dict) -> None:
        """Take `signals` ({input: signal}, the same inputs in the same order as at construction) for the next run:
        the writers stay (cosim.master.prepared_run); ConfigurationError as at construction for a bad discrete one."""
        self._groups = [(i, access, [signals[target] for target in targets])
                        for (i, access, _), targets in zip(self._groups, self._real_targets)]
        discrete = []
        for i, access, entries in self._discrete:
            for target, signal, kind in entries:
                problem = signal_problem(signals[target], kind)
                if problem:
                    raise ConfigurationError(f"signal on {target}: {problem}")
            discrete.append((i, access, [(target, signals[target], kind) for target, _, kind in entries]))
        self._discrete = discrete

    @property
    def drives(self) -> list[tuple]:
        """Per component with driven Real inputs: (its index, the Reals writer of those inputs, their signals,
        functions of t [s]), in the order apply() sets them."""
        return list(self._groups)

    @property
    def drives_discrete(self) -> bool:
        """Whether any Integer, Enumeration or Boolean input is driven (the compiled loop sets Reals only)."""
        return bool(self._discrete)

    def __bool__(self) -> bool:
        return bool(self._groups or self._discrete)

    def apply(self, t: float, coupling, initial: bool = False) -> None:
        """Set every driven input to its signal's value at t [s] (initial: just before t, as fmpy initializes a
        table's input: cosim.master.signals.value_before); the component's outputs may follow at once."""
        if initial and self:  # (without signals there is nothing to set, nor a module to load)
            from cosim.master.signals import value_before

            value = lambda signal: value_before(signal, t)  # noqa: E731
        else:
            value = lambda signal: signal(t)  # noqa: E731
        for i, access, signals in self._groups:
            access.set([value(signal) for signal in signals])
            coupling.mark_stepped(i)
        for i, access, signals in self._discrete:
            for k, (target, signal, kind) in enumerate(signals):
                try:
                    access.values[k] = discrete_value(kind, value(signal), target, t)
                except ValueError as error:
                    raise ConfigurationError(str(error)) from None
            access.set()
            coupling.mark_stepped(i)
