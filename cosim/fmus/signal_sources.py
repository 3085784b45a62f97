"""Signals as FMUs: replace each external signal of a System by a SignalSource.fmu instance (built by
`phd-cosim build`) connected to the input it drove, so that the System can be exported as SSP and run unchanged in
any FMI host. The instances are declared after the other components, so that under Gauss-Seidel they step last
and every component sees f(t_n) over the step from t_n, exactly as with the master's own signals."""
from __future__ import annotations

import math
from dataclasses import replace

from cosim.master.signals import signal_to_dict
from cosim.master.system import Component, Connection, System, split_name

KIND_NUMBERS = {"constant": 1, "step": 2, "ramp": 3, "sine": 4, "chirp": 5}
SWEEP_NUMBERS = {"linear": 1, "exponential": 2}


def signal_parameters(target: str, signal) -> dict:
    """The SignalSource start values of one signal; ValueError (naming the input) for tables and callables."""
    try:
        data = signal_to_dict(signal)
    except ValueError:
        raise ValueError(f"signal on {target}: a Python callable cannot be carried by SignalSource.fmu; use one of "
                         f"{sorted(KIND_NUMBERS)}") from None
    kind = data.pop("kind")
    if kind not in KIND_NUMBERS:
        raise ValueError(f"signal on {target}: kind {kind!r} cannot be carried by SignalSource.fmu; it carries "
                         f"{sorted(KIND_NUMBERS)}")
    if "sweep" in data:
        data["sweep"] = SWEEP_NUMBERS[data["sweep"]]
    if kind == "ramp" and math.isinf(data["duration"]):
        data["duration"] = 0.0  # SignalSource: 0 = forever
    return {"kind": KIND_NUMBERS[kind], **{k: float(v) for k, v in data.items() if k != "sweep"},
            **({"sweep": data["sweep"]} if "sweep" in data else {})}


def check_real_target(system: System, target: str) -> None:
    """ValueError (naming the input and the way out) when `target` is not a Real input: SignalSource.fmu's output
    `y` is a Real, and FMI connects only variables of one type (an SSP host refuses a Real -> Integer wire)."""
    from cosim.platform.wording import article
    from cosim.master.start_values import fmu_variables

    component, variable = split_name(target)
    fmus = {c.name: c.fmu for c in system.components}
    if component not in fmus:
        return  # named by the checks of the system itself
    v = fmu_variables(fmus[component]).get(variable)
    if v is not None and v.type != "Real":
        raise ValueError(f"signal on {target}: it drives {article(v.type)} input, but SignalSource.fmu has a Real "
                         "output, which an SSP host cannot connect to it; keep the signal in the signals file beside "
                         "the SSP (--signals-beside), which this tool's simulate reads")


def with_signal_sources(system: System, signal_source_fmu) -> System:
    """The System with every signal replaced by a SignalSource instance named signal_<component>_<input>;
    ValueError for a signal on an input that is not a Real (check_real_target)."""
    components, connections = list(system.components), list(system.connections)
    taken = {c.name for c in components}
    for target in system.signals:
        check_real_target(system, target)
    for target, signal in system.signals.items():
        component, variable = split_name(target)
        name = "signal_" + "".join(ch if ch.isalnum() else "_" for ch in f"{component}_{variable}")
        while name in taken:
            name += "_"
        taken.add(name)
        components.append(Component(name, signal_source_fmu, signal_parameters(target, signal)))
        connections.append(Connection(f"{name}.y", target))
        # the connection now sets the input: a start value for it would be ignored (and SSP readers refuse it)
        components = [replace(c, start_values={k: v for k, v in c.start_values.items() if k != variable})
                      if c.name == component else c for c in components]
    return replace(system, components=tuple(components), connections=tuple(connections), signals={})


def signals_file_signals(system: System, signals_path) -> tuple[dict, tuple, dict]:
    """(signals, record, experiment) of a signals file, each signal on a component of `system`; ValueError names the
    file and the input otherwise."""
    from cosim.formats.signals_file import read_signals_file, signals_file_experiment

    try:
        signals, record = read_signals_file(signals_path)
        experiment = signals_file_experiment(signals_path)
    except OSError as error:
        raise ValueError(f"{signals_path}: cannot be read: {error.strerror or error}") from None
    known = {c.name for c in system.components}
    for target in signals:
        if split_name(target)[0] not in known:
            raise ValueError(f"{signals_path}: signals: {target}: no component named {split_name(target)[0]!r}; "
                             f"the system has {sorted(known)}")
    rest = {k: getattr(experiment, k) for k in ("step", "algorithm", "output_interval")
            if getattr(experiment, k, None) is not None}
    return signals, record, rest


def signals_file_as_sources(system: System, signals_path, build_dir) -> System:
    """The System with the signals of a signals file on its inputs, each as a SignalSource instance (built into
    build_dir); ValueError names the file and the input for a signal on an unknown component or one the FMU cannot
    carry."""
    from cosim.fmus.build import build_signal_source

    signals, _, _ = signals_file_signals(system, signals_path)
    try:
        return with_signal_sources(replace(system, signals={**system.signals, **signals}),
                                   build_signal_source(build_dir))
    except ValueError as error:
        raise ValueError(f"{signals_path}: {error}") from None
