"""What `phd-cosim simulate` and `info` can open: a single FMU, an SSP (with its signals file) or a system file.

Each gives a System and the defaults of its experiment (start, stop, step [s], algorithm, output interval)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from cosim.formats.experiment_defaults import Experiment
from cosim.master.system import Component, System
from cosim.platform.bounded_read import regular_file_problem

# The readers of system and signals files (pydantic, yaml: about 0.1 s to import) are imported where a run has such
# a file, so a single FMU opens without them.

DEFAULT_STEPS = 500  # a single FMU without a DefaultExperiment stepSize is run in this many steps


def kind_of(path) -> str:
    """'fmu', 'ssp' or 'system' by the file's suffix; ValueError names what is allowed."""
    suffix = Path(path).suffix.lower()
    kinds = {".fmu": "fmu", ".ssp": "ssp", ".yaml": "system", ".yml": "system"}
    problem = regular_file_problem(path)
    if problem and problem != "does not exist":  # a folder, a device (/dev/null), an empty path: said first
        raise ValueError(f"{path!r} {problem}" if not str(path) else f"{path} {problem}")
    if suffix not in kinds:
        raise ValueError(f"{path}: expected an .fmu, an .ssp or a system file (.yaml), not {suffix or 'no suffix'!r}")
    if problem:
        raise ValueError(f"{path} {problem}")
    return kinds[suffix]


def single_fmu(path) -> tuple[System, Experiment]:
    """One component named after the FMU's model identifier; the experiment from its DefaultExperiment (FMI:
    startTime, stopTime, stepSize), a missing stopTime is start + 1 s (as fmpy). The step: for FMI 2.0
    co-simulation, and FMI 3.0 with clocks (which fmpy never ticks; their ticks need the step), the stepSize as it is,
    a missing one dividing the run into DEFAULT_STEPS steps; for FMI 3.0 co-simulation without clocks fmpy's output
    interval of the run as given (fmpy_cs_interval); a model-exchange-only FMU runs on
    fmpy's output grid for ME (model_exchange_interval, which ignores stepSize), of the run as given too."""
    from cosim.master.fmi.files import open_fmu

    md, _ = open_fmu(Path(path).stem, path)
    name = (md.coSimulation or md.modelExchange).modelIdentifier
    experiment = md.defaultExperiment
    get = (lambda key: float(getattr(experiment, key)) if experiment is not None and
           getattr(experiment, key) not in (None, "") else None)
    start = get("startTime") or 0.0
    stop = get("stopTime") if get("stopTime") is not None else start + 1.0
    step = get("stepSize")
    component = System(components=(Component(name, Path(path), {}),))
    if md.coSimulation is None:  # model exchange only: fmpy's output grid for ME, which ignores stepSize
        return component, Experiment(start, stop, step_rule=lambda a, b: _whole_or_default(
            model_exchange_interval(a, b), a, b))
    if md.fmiVersion.startswith("3.") and not any(v.type == "Clock" for v in md.modelVariables):
        fixed = getattr(md.coSimulation, "fixedInternalStepSize", None)
        given = float(fixed) if fixed not in (None, "") else step
        return component, Experiment(start, stop, step_rule=lambda a, b: fmpy_cs_interval(a, b, given))
    return component, Experiment(start, stop, _whole_or_default(step, start, stop))


def _whole_or_default(step: float | None, start: float, stop: float) -> float:
    """`step`, or the run from start to stop [s] in DEFAULT_STEPS steps when there is none."""
    if step is not None:
        return step
    from cosim.master.time_grid import exact
    return float((exact(stop) - exact(start)) / DEFAULT_STEPS)


def fmpy_cs_interval(start: float, stop: float, step_size: float | None) -> float:
    """fmpy simulate's output interval (its communication step) for a co-simulation FMU [s] (fmpy 0.3.32,
    simulation.simulate_fmu): step_size (fixedInternalStepSize, else the DefaultExperiment's stepSize) doubled while
    the run has more than 1000 intervals; without one fmpy.util.auto_interval: 10**(round(log10(stop - start)) - 3)
    scaled to give 500 to 1000 intervals."""
    import math

    span = stop - start
    if step_size is not None:
        interval = step_size
        while span / interval > 1000:
            interval *= 2
        return interval
    if not span > 0:
        return _whole_or_default(None, start, stop)
    h = 10.0 ** (round(math.log10(span)) - 3)
    n = span / h
    for bound, factor in ((2500, 5.0), (2000, 4.0), (1000, 2.0)):
        if n >= bound:
            return h * factor
    for bound, divisor in ((200, 5.0), (250, 4.0), (500, 2.0)):
        if n <= bound:
            return h / divisor
    return h


def model_exchange_interval(start: float, stop: float) -> float | None:
    """fmpy simulate's output interval for a model-exchange FMU [s] (fmpy.simulation.simulate_fmu and simulateME):
    10**(round(log10(stop - start)) - 3), doubled while the run has more than 1000 intervals; None when that does
    not divide the run into whole steps (the caller then takes DEFAULT_STEPS steps)."""
    import math

    span = stop - start
    if not span > 0:
        return None
    interval = 10.0 ** (round(math.log10(span)) - 3)
    while span / interval > 1000:
        interval *= 2
    ratio = span / interval
    return interval if abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) else None


def system_experiment(system: System) -> Experiment:
    """The defaults of a System built in Python: one component's as for a single FMU (single_fmu); for several,
    each of start, stop and step that every FMU declaring it in its DefaultExperiment agrees on (None where they
    differ or none declares it), start 0 when none does."""
    from cosim.master.fmi.files import open_fmu

    if len(system.components) == 1:
        return single_fmu(system.components[0].fmu)[1]
    declared: dict[str, set] = {"startTime": set(), "stopTime": set(), "stepSize": set()}
    for c in system.components:
        experiment = open_fmu(c.name, c.fmu)[0].defaultExperiment
        for key, values in declared.items():
            value = getattr(experiment, key, None) if experiment is not None else None
            if value not in (None, ""):
                values.add(float(value))
    agreed = {key: next(iter(values)) if len(values) == 1 else None for key, values in declared.items()}
    start = agreed["startTime"] if declared["startTime"] else 0.0
    return Experiment(start, agreed["stopTime"], agreed["stepSize"])


def ssp_system(path, fmu_dir, signals_path=None, allow_outside_paths: bool = False):
    """(System, Experiment, signals file or None) of the SSP with the signals file (given, or X.signals.yaml beside
    X.ssp when present) applied; its optional `experiment` key holds what SSP 1.0 cannot say (the step)."""
    from cosim.formats.signals_file import default_signals_file, read_signals_file, signals_file_experiment
    from cosim.formats.ssp import read_ssp
    from cosim.formats.ssp.reader import default_experiment

    refuse_an_fmu(path)
    system = read_ssp(path, fmu_dir)
    start, stop = default_experiment(path)
    experiment = Experiment(start_time=start, stop_time=stop)
    signals_path = Path(signals_path) if signals_path else default_signals_file(path, allow_outside_paths)
    if signals_path is not None:
        signals, record = read_signals_file(signals_path, allow_outside_paths)
        system = replace(system, signals=signals, record=record or system.record)
        experiment = _merge(experiment, signals_file_experiment(signals_path))
    return system, experiment, signals_path


def refuse_an_fmu(path) -> None:
    """An .ssp that is an FMU (a zip with a modelDescription.xml, no SSD) is refused, saying so."""
    import zipfile

    from cosim.platform.safe_zip import open_archive

    if not zipfile.is_zipfile(path):
        return
    with open_archive(path) as archive:
        names = set(archive.namelist())
    if "modelDescription.xml" in names and "SystemStructure.ssd" not in names:
        raise ValueError(f"{path} is an FMU, not an SSP; name it .fmu to simulate it alone")


def _merge(base: Experiment, override: Experiment) -> Experiment:
    return Experiment(**{k: getattr(override, k) if getattr(override, k) is not None else getattr(base, k)
                         for k in base.__dataclass_fields__})


def open_source(path, fmu_dir, signals_path=None, allow_outside_paths: bool = False):
    """(System, Experiment, kind, signals file or None) for an .fmu, .ssp or system .yaml file; a signals file
    given adds its signals and replaces the recorded names."""
    kind = kind_of(path)
    if kind == "ssp":
        system, experiment, signals_path = ssp_system(path, fmu_dir, signals_path, allow_outside_paths)
        return system, experiment, kind, signals_path
    if kind == "fmu":
        system, experiment = single_fmu(path)
    else:
        from cosim.formats.system_file import read_system_file

        system, experiment = read_system_file(path)
    if signals_path:
        from cosim.formats.signals_file import read_signals_file, signals_file_experiment

        signals, record = read_signals_file(signals_path, allow_outside_paths)
        if kind == "fmu":
            name = system.components[0].name
            signals, record = _qualified(signals, name), tuple(_qualify(r, name) for r in record)
        system = replace(system, signals={**system.signals, **signals}, record=record or system.record)
        experiment = _merge(experiment, signals_file_experiment(signals_path))
    return system, experiment, kind, signals_path


def _qualify(name: str, component: str) -> str:
    """For a single FMU 'x' means 'component.x'; 'component.x' stays."""
    return name if name.startswith(component + ".") else f"{component}.{name}"


def _qualified(signals: dict, component: str) -> dict:
    return {_qualify(target, component): signal for target, signal in signals.items()}
