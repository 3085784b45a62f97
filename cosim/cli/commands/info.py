"""`phd-cosim info X.fmu|X.ssp|system.yaml [--json]`: what the file contains."""
from __future__ import annotations

import argparse
import sys

from cosim.platform.text_forms import one_line
from cosim.platform.tool_files import temporary_folder

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def register(sub) -> None:
    p = sub.add_parser("info", help="what an FMU, an SSP or a system file contains",
                       description="An FMU: FMI version, model identifier, GUID, platforms, capabilities, default "
                       "experiment, every variable. An SSP or system file: components, connections, parameter "
                       "sets, signals.")
    p.add_argument("file", help="an .fmu, an .ssp or a system file (.yaml)")
    p.add_argument("--json", action="store_true",
                   help="print JSON instead of text (strict JSON: a NaN is null, an infinity the text "
                        "\"inf\" or \"-inf\")")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cosim.formats.inspect_files import fmu_info, format_fmu, format_system, system_info
    from cosim.formats.sources import kind_of
    from cosim.platform.text_forms import json_ready

    try:
        kind = kind_of(args.file)
        with temporary_folder("info") as fmu_dir:
            info = fmu_info(args.file) if kind == "fmu" else system_info(args.file, fmu_dir)
    except ValueError as error:  # SspError, SystemFileError and ConfigurationError are ValueErrors
        print(f"phd-cosim info: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        import json

        print(json.dumps(json_ready(info), indent=2, allow_nan=False))  # strict JSON: no NaN or Infinity
    else:
        print(format_fmu(info) if kind == "fmu" else format_system(info))
    return EXIT_OK
