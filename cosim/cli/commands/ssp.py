"""`phd-cosim ssp system.yaml --out X.ssp`: a system file as a self-contained SSP 1.0: the FMUs inside, and each
signal of the system file as an instance of SignalSource.fmu connected to the input it drives, so that ecos,
OMSimulator or FMPy run the same experiment. What SSP cannot say (the variables to record, the step size, the
algorithm) goes to X.signals.yaml beside it. `--signals-beside` keeps the signals in X.signals.yaml instead (as
before; needed for CSV tables and for signals on Integer/Boolean inputs, which SignalSource.fmu, a Real output,
cannot carry)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.platform.text_forms import one_line

EXIT_OK, EXIT_BAD_INPUT = 0, 2
BESIDE_HELP = "keep the signals in X.signals.yaml beside the SSP instead of putting them into it as SignalSource.fmu"


def register(sub) -> None:
    p = sub.add_parser("ssp", help="write a system file as a self-contained SSP (FMUs and signals inside)")
    p.add_argument("system", help="a system file (.yaml)")
    p.add_argument("--out", required=True, help="the SSP to write, e.g. loop.ssp")
    p.add_argument("--signals-beside", action="store_true", help=BESIDE_HELP)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cosim.cli.run_options import check_names
    from cosim.formats.signals_file import (check_signals_file_target, remove_stale_signals_file, signals_file_for,
                                            write_signals_file)
    from cosim.formats.ssp import write_ssp
    from cosim.formats.ssp.writer import check_writable
    from cosim.formats.system_file import read_system_file
    from cosim.master.dry_run import check_coupling, dry_initialize
    from cosim.master.start_values import check_system
    from cosim.master.input_files import system_input_files
    from cosim.platform.output_path import check_not_an_input, check_output_file
    from cosim.platform.tool_files import temporary_folder

    out = Path(args.out)
    try:
        check_output_file(out, suffixes=(".ssp",), inputs=(args.system,), what="SSP", create_folder=True)
        check_signals_file_target(signals_file_for(out))  # before any work: never written through a link
        system, experiment = read_system_file(args.system)
        try:
            check_names(system)
            system = check_system(system)  # start values typed (an Enumeration's item name is its number)
            check_not_an_input(out, [args.system, *system_input_files(system)])  # its FMUs, its CSV tables
            check_coupling(system)  # what simulate checks when it couples the FMUs: units, types, causality...
            check_writable(system, Path(args.system).stem, experiment.start_time or 0.0, experiment.stop_time)
        except ValueError as error:
            raise ValueError(f"{args.system}: {error}") from None
        rest = {k: getattr(experiment, k) for k in ("step", "algorithm", "output_interval")
                if getattr(experiment, k) is not None}
        side = {} if args.signals_beside else None
        with temporary_folder("ssp") as build:
            if system.signals and not args.signals_beside:
                system = _with_sources(_recording_its_own_outputs(system), args.system, build)
            elif system.signals:
                side, system = system.signals, _without_signals(system)
            dry_initialize(system)  # the FMUs' own checks: no SSP that cannot run is written
            out.parent.mkdir(parents=True, exist_ok=True)
            ssp = write_ssp(system, out, name=Path(args.system).stem, start_time=experiment.start_time or 0.0,
                            stop_time=experiment.stop_time)
        signals = write_signals_file(signals_file_for(ssp), side or {}, system.record, rest) \
            if side or system.record or rest else None
        if signals is None:
            remove_stale_signals_file(signals_file_for(ssp))  # an earlier export's: simulate would load it
    except (ValueError, OSError) as error:
        print(f"phd-cosim ssp: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(ssp if signals is None else f"{ssp}\n{signals}")
    return EXIT_OK


def _with_sources(system, source: str, build: str):
    """The system with each signal as a SignalSource.fmu instance; ValueError names the file, the input and the
    way out for a signal the FMU cannot carry."""
    from cosim.fmus.build import build_signal_source
    from cosim.fmus.signal_sources import check_real_target, signal_parameters, with_signal_sources

    for target, signal in system.signals.items():
        try:
            check_real_target(system, target)
        except ValueError as error:
            raise ValueError(f"{source}: signals: {error}") from None
        try:
            signal_parameters(target, signal)
        except ValueError as error:
            raise ValueError(f"{source}: signals: {error}; give --signals-beside to keep the signals in the signals "
                             "file beside the SSP") from None
    return with_signal_sources(system, build_signal_source(build))


def _without_signals(system):
    from dataclasses import replace

    return replace(system, signals={})


__all__ = ["BESIDE_HELP", "register", "run"]


def _recording_its_own_outputs(system):
    """The system with its default record written out (every output of its own components, as the master records
    them), so that the SignalSource instances added for its signals are not recorded when the SSP runs: the SSP's
    result has the system file's columns. A system with a `record:` keeps it."""
    from dataclasses import replace

    from cosim.master.coupling import default_record
    from cosim.master.fmi.files import open_fmu

    if system.record:
        return system
    return replace(system, record=tuple(name for c in system.components
                                        for name in default_record(c.name, open_fmu(c.name, c.fmu)[0].modelVariables)))
