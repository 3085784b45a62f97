"""`phd-cosim simulate X.fmu|X.ssp|system.yaml`: run a single FMU (like `fmpy simulate`), an SSP or a system file
on this master and write the results (.csv or .npz), optionally plotted."""
from __future__ import annotations

import argparse
import sys
from contextlib import nullcontext
from dataclasses import replace
from pathlib import Path

from cosim.platform.text_forms import one_line
from cosim.platform.tool_files import temporary_folder

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def register(sub) -> None:
    from cosim.cli.options import finite, integer
    from cosim.master.algorithm_names import ALGORITHM_NAMES  # the names alone: no numpy, no fmpy

    p = sub.add_parser("simulate", help="run a single FMU, an SSP or a system file (.yaml) on this master",
                       description="Run X.fmu (one component named after its model identifier), X.ssp (with "
                       "X.signals.yaml beside it, if any) or a system file, and write the results.")
    p.add_argument("system", help="an .fmu, an .ssp or a system file (.yaml)")
    p.add_argument("--start-time", type=finite(), help="start time [s] (default: the file's default experiment, or 0)")
    p.add_argument("--stop-time", type=finite(), help="stop time [s] (default: the file's default experiment)")
    p.add_argument("--step", type=finite(positive=True),
                   help="macro (communication) step [s]; must divide the run (default: the file's default "
                   "experiment; an FMU without stepSize: the run in 500 steps)")
    p.add_argument("--algorithm", choices=ALGORITHM_NAMES, help="coupling (default: the file's, or gauss-seidel); "
                   "jacobi-exchange-after-step is ecos's and libcosim's data flow, jacobi (= "
                   "jacobi-exchange-before-step) this master's earlier Jacobi")
    p.add_argument("--set", action="append", default=[], metavar="[COMP.]VAR=VALUE",
                   help="override a start value (repeatable); a single FMU's component name may be left out")
    p.add_argument("--start-values", nargs="+", action="extend", default=[], metavar="NAME VALUE",
                   help="fmpy's spelling of --set: pairs NAME VALUE ...")
    p.add_argument("--signals", help="signals file (default for an SSP: X.signals.yaml beside it, if any)")
    p.add_argument("--input", "--input-file", dest="input", metavar="CSV",
                   help="input table: first column time [s], then one column per input")
    p.add_argument("--interpolation", choices=["auto", "hold", "linear"], default="auto",
                   help="of --input between rows: auto = linear for continuous Real inputs, hold for discrete "
                   "ones (fmpy's rule; default)")
    p.add_argument("--record", "--output-variables", dest="record", nargs="+", action="extend", default=[],
                   metavar="VAR", help="variables to record, glob patterns allowed ('plant.*'; repeatable, the lists "
                   "add up); default: every output (Real, Integer, Enumeration, Boolean), as fmpy")
    p.add_argument("--output-interval", type=finite(positive=True), metavar="S",
                   help="record every S seconds, a whole multiple of the step (default: every step)")
    p.add_argument("--out", "--output-file", dest="out", default="results.csv",
                   help="results: .csv or .npz, - for CSV on standard output (default: results.csv)")
    p.add_argument("--plot", action="store_true", help="also plot the results to OUT with the suffix .png")
    p.add_argument("--show", action="store_true", help="with --plot, open a window when a display exists")
    p.add_argument("--allow-outside-paths", action="store_true",
                   help="let the signals file name CSV tables outside its own folder (refused by default)")
    p.add_argument("--discard-retries", type=integer(0, 20), default=0, metavar="D",
                   help="retake a discarded step in up to 2**D substeps after rolling every FMU back (0)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 when an FMU asks to terminate the simulation early (default: a note, exit 0)")
    p.add_argument("--timeout", type=finite(positive=True), metavar="S",
                   help="wall-clock limit of the run [s], checked between macro steps (default: none)")
    add_solver_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")
    p.set_defaults(run=run)


def add_solver_options(p) -> None:
    """--solver, --rtol, --atol, --rk4-step: how model-exchange components are integrated (co-simulation ones
    ignore them; cosim.master.integrators)."""
    from cosim.cli.options import finite
    from cosim.master.integrators import SOLVERS

    p.add_argument("--solver", choices=SOLVERS, help="integrator of model-exchange components: cvode (default, "
                   "as fmpy: BDF, rootfinding for state events), dopri5 (adaptive Runge-Kutta 5(4): no restart "
                   "cost when inputs change at every macro step), rk4 (fixed step, bit-reproducible) or euler")
    p.add_argument("--rtol", type=finite(positive=True), metavar="R",
                   help="cvode's and dopri5's relative tolerance (default: the FMU's default experiment's tolerance, or 1e-5)")
    p.add_argument("--atol", type=finite(positive=True), metavar="A",
                   help="cvode's and dopri5's absolute tolerance (default: rtol times each state's nominal value, as fmpy)")
    p.add_argument("--rk4-step", type=finite(positive=True), metavar="S",
                   help="largest substep of rk4 and euler [s] (default: one substep per macro step)")


def _fail(message: str, code: int) -> int:
    print(f"phd-cosim simulate: {one_line(message)}", file=sys.stderr)
    return code


def run(args: argparse.Namespace) -> int:
    from cosim.master.execution import PartialResultError, simulate
    from cosim.formats.results import write_result
    from cosim.errors import SimulationError

    from cosim.platform.output_path import check_output_file

    try:
        check_output_file(args.out, allow_stdout=True, inputs=(args.system, args.input, args.signals))
        if args.plot and args.out == "-":
            raise ValueError("--plot needs a results file (--out), not standard output")
    except ValueError as error:
        return _fail(str(error), EXIT_BAD_INPUT)
    from cosim.platform.interrupts import Interrupted, remove_on_hard_stop
    from cosim.platform.results_stdout import ResultsOnStdout

    # `--out -`: what FMU code prints goes to stderr, standard output carries the CSV alone
    # an SSP's FMUs are unpacked into a folder of this run's; an .fmu or a system file needs none
    unpacks = Path(str(args.system)).suffix.lower() == ".ssp"
    with ResultsOnStdout(args.out == "-") as stdout, (temporary_folder("ssp") if unpacks else nullcontext()) as fmu_dir:
        if fmu_dir is not None:
            remove_on_hard_stop(fmu_dir)
        try:
            system, config, metadata = prepare(args, fmu_dir)
            if args.plot:  # the figure's line count before the run, not after it
                from cosim.formats.plotting import check_line_count

                check_line_count(list(system.record) or _default_record(system), f"--plot {Path(args.out).with_suffix('.png')}")
        except (ValueError, OSError) as error:  # SspError, SystemFileError, ConfigurationError are ValueErrors
            return _fail(_in_file(args.system, error), EXIT_BAD_INPUT)
        def keep(rows, error) -> None:
            """The rows on disk before any FMU code runs at the end (fmi2Terminate, fmi2FreeInstance)."""
            with stdout.writing():  # `--out -`: the CSV alone on standard output (cosim.platform.results_stdout)
                if error is None:
                    write_result(rows, args.out, {**metadata, "events": rows.events})
                elif isinstance(error, Interrupted):
                    if len(rows):
                        write_result(rows, args.out, {**metadata, "interrupted": str(error)})
                        error.note = f"the {len(rows)} rows recorded before it are written to {args.out}"
                elif len(rows):
                    write_result(rows, args.out, {**metadata, "error": str(error)})
                    print(f"{len(rows)} rows recorded before the failure written to {args.out}", file=sys.stderr)
                sys.stdout.flush()  # the CSV leaves this process before the FMUs' end code runs

        try:
            result = simulate(system, config, keep=keep)
        except Interrupted:
            raise  # one line (cosim.cli.exit_policy), exit 130 / 143
        except PartialResultError as error:
            return _fail(str(error), EXIT_FAILED)
        except (SimulationError, ValueError) as error:  # the system does not fit its FMUs
            return _fail(_in_file(args.system, error), EXIT_BAD_INPUT)
        figure = _plot(args, result, metadata["units"], metadata["discrete"]) if args.plot else None
    ended = [e for e in result.events if e.get("event") == "terminated"]
    if ended:  # the model's normal end: a note, or a failure with --strict
        e = ended[0]
        last = float(result["time"][-1])
        print(f"phd-cosim simulate: {'error' if args.strict else 'note'}: {e['component']} asked to terminate the "
              f"simulation at t = {e['time']!r} s" + (f" ({one_line(e['message'])})" if e["message"] else "") +
              f"; {len(result)} rows written to {args.out}, the last at t = {last!r} s" +
              (f" ({e['last_row']})" if e.get("last_row") else ""), file=sys.stderr)
        if args.strict:
            return EXIT_FAILED
    if not args.quiet:
        summary = sys.stderr if args.out == "-" else sys.stdout  # `--out -`: stdout holds the CSV alone
        print(f"{len(result)} rows, t = {float(result['time'][0])!r} .. {float(result['time'][-1])!r} s, "
              f"{len(result.dtype.names) - 1} variables -> {args.out}" + (f", {figure}" if figure else ""),
              file=summary)
        retried = [e for e in result.events if e.get("event") == "retried"]
        if retried:
            print(f"{len(retried)} discarded steps were retaken in substeps (listed in the .npz metadata)",
                  file=summary)
    return EXIT_OK


def prepare(args: argparse.Namespace, fmu_dir):
    """(System, SimulationConfig, metadata) from the arguments, every option checked before any step."""
    from cosim.formats.sources import open_source

    system, experiment, kind, signals_source = open_source(args.system, fmu_dir, args.signals,
                                                           args.allow_outside_paths)
    _check_out_reads_nothing(args, system, signals_source)
    system, config, metadata = prepare_system(system, experiment, args, signals_source)
    metadata["source"] = {"file": Path(args.system).name, "kind": kind}
    return system, config, metadata


def _check_out_reads_nothing(args: argparse.Namespace, system, signals_source) -> None:
    """--out is none of the files the run reads: the system file, the FMUs it names, the signals file and its CSV
    tables, --input (the same file through any link); OutputPathError (a ValueError) names both."""
    from cosim.master.input_files import system_input_files
    from cosim.platform.output_path import check_not_an_input

    out = getattr(args, "out", None)
    inputs = [args.system, args.input, args.signals, signals_source, *system_input_files(system)]
    if out is not None:
        check_not_an_input(out, inputs)
    if out not in (None, "-") and getattr(args, "plot", False):  # the figure beside it: OUT with the suffix .png
        check_not_an_input(Path(out).with_suffix(".png"), inputs, "--plot")


def prepare_system(system, experiment, args: argparse.Namespace, signals_source=None):
    """(System, SimulationConfig, metadata) of an opened system and its experiment's defaults with the options of
    `args` (this command's: set, start_values, input, interpolation, record, start_time, stop_time, step,
    output_interval, algorithm, quiet, discard_retries, timeout) applied and checked against the FMUs; metadata
    holds the recorded variables' units and the names of the discrete ones (drawn as steps)."""
    from cosim.master.execution import SimulationConfig
    from cosim.formats.metadata import run_metadata
    from cosim.cli.run_options import expand_record, input_table_signals, qualified_sets
    from cosim.master.time_grid import TooManySteps, whole_multiple
    from cosim.master.table_bound import bounded_table
    from cosim.formats.units import discrete_names, units_of

    from cosim.master.dry_run import dry_initialize
    from cosim.cli.set_option import apply_sets
    from cosim.master.start_values import check_system

    system = apply_sets(system, qualified_sets(system, args.set, args.start_values))
    if args.input:
        system = replace(system, signals={**system.signals, **input_table_signals(system, args.input,
                                                                                  args.interpolation)})
    record = expand_record(system, args.record or system.record)
    system = replace(system, record=record)
    start = _first(args.start_time, experiment.start_time, 0.0)
    stop = _first(args.stop_time, experiment.stop_time)
    step = _first(args.step, experiment.default_step(start, stop))
    if stop is None:
        raise ValueError(f"{args.system} has no default stop time: give --stop-time")
    if step is None:
        raise ValueError(f"{args.system} has no default step: give --step")
    interval = _first(args.output_interval, experiment.output_interval)
    every = 1
    if interval is not None:
        every = whole_multiple(interval, step)
        if every is None:
            raise ValueError(f"--output-interval {interval!r} is not allowed; it must be a whole multiple >= 1 of "
                             f"the step {step!r} s")
    config = SimulationConfig(stop_time=stop, step=step, start_time=start,
                              algorithm=_first(args.algorithm, experiment.algorithm, "gauss-seidel"),
                              record_every=every, progress=not args.quiet, discard_retries=args.discard_retries,
                              timeout=args.timeout,
                              solver=_first(getattr(args, "solver", None), experiment.solver, "cvode"),
                              rtol=_first(getattr(args, "rtol", None), experiment.rtol),
                              atol=_first(getattr(args, "atol", None), experiment.atol),
                              rk4_step=_first(getattr(args, "rk4_step", None), experiment.rk4_step))
    try:
        n = config.steps()
    except TooManySteps as error:  # say where the values came from: an option, or the file's default experiment
        given = [_origin(args, experiment, key) for key in ("stop_time", "step")]
        if config.start_time:
            given.append(_origin(args, experiment, "start_time"))
        raise ValueError(f"{', '.join(g for g in given if g)}: {error}") from None
    if n % every:
        raise ValueError(f"--output-interval {interval!r} s does not divide the run of {n} steps of {step!r} s")
    system = check_system(system, signals_source)  # start values, signals and recorded names against the FMUs
    names = list(record) or _default_record(system)
    bounded_table(n, every, len(names), step, args.system)  # the table fits in memory, before any FMU runs
    dry_initialize(system, config.start_time)       # and the FMUs' own checks of their start values
    metadata = run_metadata(system, config)
    fmus = {c.name: c.fmu for c in system.components}
    metadata["units"] = units_of(fmus, ["time", *names])
    metadata["discrete"] = discrete_names(fmus, names)
    return system, config, metadata


_OPTION_OF = {"stop_time": "--stop-time", "step": "--step", "start_time": "--start-time"}
_FMI_ATTRIBUTE = {"stop_time": "stopTime", "step": "stepSize", "start_time": "startTime"}


def _origin(args, experiment, key: str) -> str:
    """Where the run's `key` (stop_time, step, start_time) came from: `--stop-time 1e300`, or the file's attribute
    (`X.fmu DefaultExperiment stopTime = 1e300`, `system.yaml experiment.stop_time = 1e300`); "" when neither."""
    option, value = getattr(args, key, None), getattr(experiment, key, None)
    if option is not None:
        return f"{_OPTION_OF[key]} {option!r}"
    if value is None:
        return ""
    if Path(str(args.system)).suffix.lower() in (".fmu", ".ssp"):
        return f"{args.system} DefaultExperiment {_FMI_ATTRIBUTE[key]} = {value!r}"
    return f"{args.system} experiment.{key} = {value!r}"


def _default_record(system) -> list[str]:
    from cosim.master.fmi.files import open_fmu

    from cosim.master.coupling import default_record

    return [n for c in system.components for n in default_record(c.name, open_fmu(c.name, c.fmu)[0].modelVariables)]


def _in_file(path, error) -> str:
    """The message with the file it concerns in front, once."""
    message = one_line(error)  # escaped for the terminal
    return message if str(path) in message else f"{path}: {message}"


def _first(*values):
    return next((v for v in values if v is not None), None)


def _plot(args, result, units: dict, discrete=()) -> Path:
    from cosim.formats.plotting import plot_result

    figure = Path(args.out).with_suffix(".png")
    if len(result.dtype.names) <= 1:
        print(f"phd-cosim simulate: note: {args.out} has no columns besides time; no figure", file=sys.stderr)
        return None
    plot_result(result, units, figure, show=args.show, discrete=discrete)
    return figure
