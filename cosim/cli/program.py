"""The `phd-cosim` command: a thin layer over the library (one function per subcommand)."""
from __future__ import annotations

import argparse
import math
import os
import sys
from contextlib import contextmanager
from typing import Sequence

from cosim.cli.options import (OneLineParser, absolute_paths, finite, integer, join_negative_numbers,
                              options_with_values)
from cosim.cli.commands import info as info_command
from cosim.cli.commands import plot as plot_command
from cosim.cli.commands import simulate as simulate_command
from cosim.cli.commands import ssp as ssp_command
from cosim.cli.commands.version import version_text
from cosim.platform.text_forms import one_line

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: what a shell reports for a command whose reader went away (`| head`)
INTERRUPTIBLE = ("simulate", "run", "paper", "sweep", "check", "export-ssp", "ssp")  # run FMU code: SIGINT/SIGTERM
# only set a flag (never an exception inside an FMU), runs stop at a step boundary, exit 130 / 143


def _build(args: argparse.Namespace) -> int:
    from cosim.platform.output_path import check_output_folder

    try:
        check_output_folder(args.out)
    except ValueError as error:
        print(f"phd-cosim build: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from cosim.fmus.native_build import NativeBuildError, compilers, missing_platforms_note

    flag = "--native" if args.native else f"--fmi {args.fmi}"
    try:
        if args.fmi in ("2", "all") and args.native:
            from cosim.fmus.native_build import build_controller_native
            from cosim.fmus.plant_build import build_plant_native

            print(build_controller_native(args.out))
            print(build_plant_native(args.out))
        elif args.fmi in ("2", "all"):
            from cosim.fmus.build import build_controller, build_signal_source
            from cosim.fmus.plant_build import build_plant

            print(build_controller(args.out))
            print(build_plant(args.out))
            print(build_signal_source(args.out))
        if args.fmi in ("3", "all"):  # the FMI 3.0 FMUs are C only: --native or not
            from cosim.fmus.native_fmi3 import build_controller_clocked, build_controller_fmi3, build_plant_fmi3

            flag = f"--fmi {args.fmi}"
            print(build_controller_fmi3(args.out))
            print(build_controller_clocked(args.out))
            print(build_plant_fmi3(args.out))
    except NativeBuildError as error:
        print(f"phd-cosim build {flag}: {error}", file=sys.stderr)  # a compiler's lines, as it wrote them
        return EXIT_FAILED
    note = missing_platforms_note() if args.native or args.fmi != "2" else None
    if note:  # the FMUs are complete for the platforms built (and carry their sources for any other)
        print(f"phd-cosim build {flag}: built for {', '.join(compilers())} only; {note}", file=sys.stderr)
    return EXIT_OK


def _host_env(args: argparse.Namespace) -> int:
    from cosim.fmus.host_env import host_environment

    try:
        env = host_environment()
    except FileNotFoundError as error:
        print(f"phd-cosim host-env: {one_line(error)}", file=sys.stderr)
        return EXIT_FAILED
    for name, value in env.items():
        print(f"export {name}={value}")
    return EXIT_OK


def _match(args: argparse.Namespace) -> int:
    from cosim.analysis.matching import match_pd

    try:
        m = match_pd(args.k_pd, args.b_pd, args.inertia)
    except ValueError as error:
        print(f"phd-cosim match: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    overflow = [f"{key} = {value!r}" for key, value in m.as_dict().items() if not math.isfinite(value)]
    if overflow:  # JSON has no Infinity, and an infinite gain is no design
        print(f"phd-cosim match: --k-pd {args.k_pd!r} --b-pd {args.b_pd!r} --inertia {args.inertia!r} give "
              f"{', '.join(overflow)}; choose inputs whose results are finite numbers", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        import json

        print(json.dumps(m.as_dict(), indent=2))
    else:
        print(f"PD  k_PD = {m.k_pd:g} N.m/rad, b_PD = {m.b_pd:g} N.m.s/rad on m = {m.inertia:g} kg.m2: "
              f"zeta = {m.zeta:.4f}")
        print(f"PHD beta  = {m.beta:.4f}          (eq. 12)")
        print(f"    k_PHD = {m.k_phd:.4f} N.m/rad  (eq. 13)")
        print(f"predicted overshoot        = {m.overshoot_pct:.3f} %     (eq. 6, any inertia)")
        print(f"damped natural frequency   = {m.damped_frequency:.4f} rad/s (eq. 10, at m = {m.inertia:g} kg.m2)")
    return EXIT_OK


def _with_sets(system, items: Sequence[str]):
    from cosim.cli.set_option import apply_sets

    return apply_sets(system, items)


def _export_ssp(args: argparse.Namespace) -> int:
    from cosim.fmus.standard_loop import standard_closed_loop
    from cosim.formats.ssp import write_ssp
    from cosim.platform.tool_files import temporary_folder
    from cosim.fmus.build import build_controller
    from cosim.fmus.plant_build import build_plant

    from cosim.master.dry_run import dry_initialize
    from cosim.platform.output_path import check_output_file
    from cosim.cli.set_option import parse_sets

    try:
        parse_sets(args.set)
        check_output_file(args.out, suffixes=(".ssp",), inputs=(args.signals,))
        if args.signals_beside and not args.signals:
            raise ValueError("--signals-beside needs --signals FILE (the signals to keep beside the SSP)")
        if args.signals_beside:
            from cosim.formats.signals_file import check_signals_file_target, signals_file_for

            check_signals_file_target(signals_file_for(args.out))  # never written through a link
    except ValueError as error:
        print(f"phd-cosim export-ssp: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with temporary_folder("export") as build:
        system = standard_closed_loop(build_controller(build), build_plant(build), ctrl={"q_des": 1.0})
        try:
            system = _with_sets(system, args.set)
            beside = None
            if args.signals and args.signals_beside:  # the signals file copied beside the SSP, read by simulate
                from cosim.fmus.signal_sources import signals_file_signals

                beside = signals_file_signals(system, args.signals)
            elif args.signals:  # each signal becomes a SignalSource.fmu instance inside the SSP
                from cosim.fmus.signal_sources import signals_file_as_sources

                system = signals_file_as_sources(system, args.signals, build)
            dry_initialize(system, couple=True)  # the run's checks and the FMUs' own: no SSP that cannot run is written
            print(write_ssp(system, args.out, name="phd_closed_loop", stop_time=args.stop_time))
            if beside is not None:
                from cosim.formats.signals_file import signals_file_for, write_signals_file

                print(write_signals_file(signals_file_for(args.out), *beside))
        except ValueError as error:
            print(f"phd-cosim export-ssp: {one_line(error)}", file=sys.stderr)
            return EXIT_BAD_INPUT
    return EXIT_OK


def _paper(args: argparse.Namespace) -> int:
    from cosim.platform.output_path import check_output_folder
    from cosim.experiments.paper import write_paper

    try:
        check_output_folder(args.out)
    except ValueError as error:
        print(f"phd-cosim paper: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from cosim.platform.folder_lock import FolderInUseError

    try:
        data = write_paper(args.out, workers=args.workers, fmus=args.fmus, progress=not args.quiet)
    except FolderInUseError as error:
        print(f"phd-cosim paper: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{len(data['step'])} step runs, stability margins, impedance and loops in {data['runtime_s']:.1f} s "
          f"-> {args.out}/report.md, results.json and the figures")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import cosim.checks  # noqa: F401 - registers kind: system and the expect: checks with the loader
    from cosim.errors import ScenarioError, SimulationError
    from cosim.experiments.loader import DATA, bundled_scenarios, load_scenario
    from cosim.experiments.paper import write_paper
    from cosim.experiments.run import RUNNERS
    from cosim.master.execution import PartialResultError
    from cosim.platform.output_path import check_output_folder

    path = Path(args.scenario)
    if not path.is_file() and (DATA / f"{args.scenario}.yaml").is_file():
        path = DATA / f"{args.scenario}.yaml"  # a bundled scenario by name, e.g. t1_t3_steps
    from cosim.cli.sweep import is_sweep_file, run_sweep_file

    if is_sweep_file(path):
        return run_sweep_file(str(path), args.out, scheduler=args.scheduler, workers=args.workers,
                              resume=args.resume, quiet=args.quiet, command="run")
    given = [flag for flag, value in (("--resume", args.resume or None), ("--workers", args.workers),
                                      ("--scheduler", args.scheduler)) if value is not None]
    if given:
        print(f"phd-cosim run: {' and '.join(given)}: only for kind: sweep files, and {args.scenario} is not one",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        if not path.exists():
            bundled = ", ".join(p.stem for p in bundled_scenarios())
            raise ScenarioError(f"{args.scenario}: no such file, and no bundled scenario of that name; the bundled "
                                f"ones are {bundled}")
        check_output_folder(args.out)
        kind = load_scenario(path)["kind"]
        if kind not in RUNNERS:  # a kind registered by a layer above (cosim.checks: kind: system)
            raise ScenarioError(f"{path}: kind: {kind} is run by `phd-cosim check {path}` (with its expect: "
                                f"entries); `run` runs the kinds {', '.join(RUNNERS)}")
        write_paper(args.out, workers=1, scenarios=[path], progress=not args.quiet)
    except (ScenarioError, ValueError) as error:  # ConfigurationError is a ValueError too
        print(f"phd-cosim run: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (PartialResultError, SimulationError) as error:
        print(f"phd-cosim run: {path.name}: {one_line(error)}", file=sys.stderr)
        return EXIT_FAILED
    print(f"{path.name} -> {args.out}/report.md, results.json and its figures")
    return EXIT_OK


class _VersionAction(argparse.Action):
    """--version: argparse's version action with the version read only when asked for (installed, importlib.metadata
    scans site-packages: about 0.1 s that a run does not need)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest, nargs=0, default=default,
                         help=help or "show program's version number and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        parser._print_message(version_text() + "\n", sys.stdout)
        parser.exit()


def make_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="phd-cosim", description="PHD impedance controller co-simulation")
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    build = sub.add_parser("build", help="build PHDController.fmu, ArmPlant.fmu and SignalSource.fmu "
                                            "(--fmi 3: the FMI 3.0 FMUs)")
    build.add_argument("--out", default="build/fmu", help="output folder (default: build/fmu)")
    build.add_argument("--native", action="store_true",
                       help="build the C twins PHDController_native.fmu and ArmPlant_native.fmu instead (gcc)")
    build.add_argument("--fmi", choices=("2", "3", "all"), default="2",
                       help="FMI version: 2 (default, the FMUs above), 3 (the C FMI 3.0 co-simulation FMUs "
                            "PHDController_fmi3.fmu, PHDController_clocked.fmu with the input clock `sample`, and "
                            "ArmPlant_fmi3.fmu; gcc) or all (both)")
    build.set_defaults(run=_build)

    host_env = sub.add_parser("host-env", help="environment a non-Python FMI host needs to run the FMUs")
    host_env.set_defaults(run=_host_env)

    export = sub.add_parser("export-ssp", help="the standard closed loop (unit step on q_des) as SSP, FMUs inside")
    export.add_argument("--out", default="system.ssp", help="SSP file to write (default: system.ssp)")
    export.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                        help="start value of a parameter or input, e.g. plant.J=1.0 (repeatable)")
    export.add_argument("--stop-time", type=finite(positive=True), default=2.0,
                        help="DefaultExperiment stop time [s] (2)")
    export.add_argument("--signals", metavar="FILE",
                        help="signals file: each signal goes into the SSP as a SignalSource.fmu instance")
    export.add_argument("--signals-beside", action="store_true", help=ssp_command.BESIDE_HELP)
    export.set_defaults(run=_export_ssp)

    simulate_command.register(sub)
    ssp_command.register(sub)
    info_command.register(sub)
    plot_command.register(sub)

    paper = sub.add_parser("paper", help="reproduce the paper's experiments: figures, report.md, results.json")
    paper.add_argument("--out", default="out/paper", help="output folder (default: out/paper)")
    paper.add_argument("--workers", type=integer(1, 64), default=2,
                       help="processes to run the scenarios in (2)")
    paper.add_argument("--fmus", choices=("python", "native"), default="python",
                       help="run on the pythonfmu FMUs (default, the product) or on their C twins (same numbers, "
                            "faster)")
    paper.add_argument("--quiet", action="store_true", help="no progress bar")
    paper.set_defaults(run=_paper)

    run = sub.add_parser("run", help="run one scenario file (or a bundled one by name) and write its results")
    run.add_argument("scenario", help="a scenario .yaml, or the name of a bundled one: " +
                     "t1_t3_steps, t4_hardware_steps, t4_stability, f1_frequency, hysteresis_loops")
    run.add_argument("--out", default="out/run", help="output folder (default: out/run)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    for flag, options in (("--resume", {"action": "store_true"}), ("--workers", {"type": integer()}),
                          ("--scheduler", {})):
        run.add_argument(flag, **options, help=f"kind: sweep files only: as `phd-cosim sweep {flag}`")
    run.set_defaults(run=_run)

    from cosim.cli.sweep import add_parser as add_sweep_parser

    add_sweep_parser(sub)
    from cosim.cli.check import add_parser as add_check
    add_check(sub)

    match = sub.add_parser("match", help="PHD gains matching a PD controller, eqs. (12)-(13)")
    match.add_argument("--k-pd", type=finite(positive=True), required=True, help="PD stiffness [N.m/rad]")
    match.add_argument("--b-pd", type=finite(positive=True), required=True,
                       help="PD damping [N.m.s/rad]")
    match.add_argument("--inertia", type=finite(positive=True), required=True,
                       help="nominal inertia [kg.m2]")
    match.add_argument("--json", action="store_true", help="print JSON instead of text")
    match.set_defaults(run=_match)
    return parser


class _Terminated(BaseException):
    """SIGTERM during a command that has no step boundaries to stop at (build, export-ssp, ...)."""


def _raise_terminated(_signum, _frame):
    raise _Terminated


@contextmanager
def _sigterm_unwinds(exiting: bool):
    """SIGTERM raises _Terminated inside the block (main thread only). After it, the previous handler is back; or,
    when the process `exiting` after the command, SIGTERM is ignored so that the exit's own cleanup (atexit:
    extracted FMUs) is not cut short."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_IGN if exiting else previous)


class _StdoutNamingErrors:
    """sys.stdout as it is, except that a failed write or flush (a full disk under `> file`) raises an
    OutputWriteError naming standard output; a reader gone (BrokenPipeError) stays what it is."""

    def __init__(self, stream):
        self._stream = stream

    def _named(self, call, *args):
        from cosim.platform.tool_files import OutputWriteError

        try:
            return call(*args)
        except (BrokenPipeError, OutputWriteError, ValueError):
            raise
        except OSError as error:
            raise OutputWriteError("-", error) from error

    def write(self, text):
        return self._named(self._stream.write, text)

    def writelines(self, lines):
        return self._named(self._stream.writelines, lines)

    def flush(self):
        return self._named(self._stream.flush)

    def __getattr__(self, name):
        return getattr(self._stream, name)


@contextmanager
def _stdout_named_on_failure():
    """sys.stdout wrapped in _StdoutNamingErrors for the command; the stream itself is back afterwards."""
    original = sys.stdout
    sys.stdout = _StdoutNamingErrors(original)
    try:
        yield
    finally:
        if isinstance(sys.stdout, _StdoutNamingErrors):
            try:
                sys.stdout.flush()  # what is still buffered fails here, named, while the handlers are in place
            finally:
                sys.stdout = original


def main(argv: Sequence[str] | None = None) -> int:
    """Run a subcommand; anything unexpected is one line on stderr and exit code 1, never a traceback (set
    PHD_COSIM_TRACEBACK=1 to see it).

    As a program (`phd-cosim ...`, argv None) the process then exits normally: the exit functions remove the
    temporary folders and defuse pythonfmu 0.7.0's exit-time double release (cosim.platform.pythonfmu_exit); the
    output streams are flushed here, so a reader that went away (`| head`) costs no traceback at exit.

    A reader of standard output (or error) that went away while the command wrote (`phd-cosim info X.fmu | head
    -5`) ends the command quietly with EXIT_BROKEN_PIPE (141, as a command killed by SIGPIPE): the Python
    documentation's way (signal module, "Note on SIGPIPE"): the stream is pointed at /dev/null with dup2, so
    the interpreter's flush at exit has nothing to fail on, while SIGPIPE keeps Python's disposition (ignored:
    a dask connection that breaks is an error to handle, not a silent death). Not 0: the output is incomplete
    (`simulate --out -`); not 1, the project's "the run failed"."""
    try:
        code = _main(argv)
        if argv is None:
            sys.stdout.flush()  # inside the try: a reader gone shows here, not at the interpreter's exit
    except BrokenPipeError:
        _flush_or_detach(sys.stdout, sys.stderr)
        return EXIT_BROKEN_PIPE
    if argv is None:
        _flush_or_detach(sys.stdout, sys.stderr)
    return code


def _flush_or_detach(*streams) -> None:
    """Flush each stream; one whose reader is gone is pointed at /dev/null, so the interpreter's own flush at exit
    finds nothing to write and prints no 'Exception ignored' line."""
    for stream in streams:
        try:
            stream.flush()
        except (OSError, ValueError):
            try:
                os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
            except (OSError, ValueError):
                pass


def _warnings_in_one_line(prog: str) -> None:
    """Warnings (an FMU moved the working directory, an algebraic loop, ...) as one line on stderr naming the
    command, not Python's file:line and source line."""
    import warnings

    warnings.formatwarning = lambda message, category, *_rest, **_kw: (
        f"{prog}: warning: {' '.join(str(message).split())}\n")


def _main(argv: Sequence[str] | None) -> int:
    parser = make_parser()
    as_program = argv is None  # `phd-cosim ...` / `python -m cosim.cli`: the process ends with the command
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = absolute_paths(parser.parse_args(join_negative_numbers(argv, options_with_values(parser))))
    except SystemExit as stop:  # a usage error (one line, see OneLineParser) or --help
        return stop.code if isinstance(stop.code, int) else EXIT_OK
    _warnings_in_one_line(f"phd-cosim {args.command}")
    try:
        from cosim.platform.interrupts import release_signals
        from cosim.cli.exit_policy import run_interruptible

        if args.command in INTERRUPTIBLE:
            from cosim.cli.exit_policy import end_if_stuck

            with _stdout_named_on_failure():
                code = run_interruptible(args.run, args, f"phd-cosim {args.command}")
            return end_if_stuck(f"phd-cosim {args.command}", code, as_program)
        held = release_signals()
        if held:  # a signal arrived before the command began
            return held
        with _sigterm_unwinds(exiting=as_program), _stdout_named_on_failure():  # like Ctrl-C: temporary folders
            return args.run(args)                                 # and .part files are removed on the way out
    except KeyboardInterrupt:
        print(f"phd-cosim {args.command}: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print(f"phd-cosim {args.command}: interrupted by SIGTERM", file=sys.stderr)
        return 143
    except BrokenPipeError:
        raise  # the reader of our output went away: quiet, see main()
    except Exception as error:  # noqa: BLE001 - the last line of defence of a command-line tool
        if os.environ.get("PHD_COSIM_TRACEBACK"):
            raise
        print(f"phd-cosim {args.command}: {_last_resort_text(error)}", file=sys.stderr)
        return EXIT_FAILED


def _last_resort_text(error: Exception) -> str:
    """The line for an error no command handled: a failed write names its output (OutputWriteError: '/dev/full:
    not written: No space left on device'); anything else its type and text."""
    from cosim.platform.tool_files import OutputWriteError

    if isinstance(error, OutputWriteError):
        return one_line(error)
    return f"{type(error).__name__}: {one_line(error)}"
