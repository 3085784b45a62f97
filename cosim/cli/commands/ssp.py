"""`phd-cosim ssp system.yaml --out X.ssp`: a system file as SSP 1.0 (FMUs inside), its signals, record and step
in X.signals.yaml beside it."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def register(sub) -> None:
    p = sub.add_parser("ssp", help="write a system file as an SSP (FMUs inside) and its signals file beside it")
    p.add_argument("system", help="a system file (.yaml)")
    p.add_argument("--out", required=True, help="the SSP to write, e.g. loop.ssp")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cosim.formats.signals_file import signals_file_for, write_signals_file
    from cosim.formats.ssp import write_ssp
    from cosim.cli.run_options import check_names
    from cosim.formats.system_file import read_system_file

    out = Path(args.out)
    try:
        if out.suffix.lower() != ".ssp":
            raise ValueError(f"--out {out}: the file must end in .ssp")
        system, experiment = read_system_file(args.system)
        try:
            check_names(system)
        except ValueError as error:
            raise ValueError(f"{args.system}: {error}") from None
        out.parent.mkdir(parents=True, exist_ok=True)
        ssp = write_ssp(system, out, name=Path(args.system).stem, start_time=experiment.start_time or 0.0,
                        stop_time=experiment.stop_time)
        rest = {k: getattr(experiment, k) for k in ("step", "algorithm", "output_interval")
                if getattr(experiment, k) is not None}
        signals = write_signals_file(signals_file_for(ssp), system.signals, system.record, rest) \
            if system.signals or system.record or rest else None
    except (ValueError, OSError) as error:
        print(f"phd-cosim ssp: {' '.join(str(error).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(ssp if signals is None else f"{ssp}\n{signals}")
    return EXIT_OK
