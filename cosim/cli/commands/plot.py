"""`phd-cosim plot RESULT.csv|.npz [VAR ...] [--out FIG.png] [--show]`: one axis per unit, time on x."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.platform.bounded_read import regular_file_problem
from cosim.platform.text_forms import one_line

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def register(sub) -> None:
    p = sub.add_parser("plot", help="plot a result file: one axis per unit, legend component.variable",
                       description="Units come from the .npz metadata; for a CSV from the FMUs its header names "
                       "(COMPONENT.fmu beside the CSV or in the current folder) or from --units-from.")
    p.add_argument("result", help="a results .csv or .npz written by phd-cosim simulate")
    p.add_argument("variables", nargs="*", metavar="VAR", help="columns to plot, glob patterns allowed (default: all)")
    p.add_argument("--out", help="figure file: .png, .svg or .pdf (default: RESULT with the suffix .png)")
    p.add_argument("--show", action="store_true", help="also open a window, when a display exists")
    p.add_argument("--units-from", action="append", default=[], metavar="FILE",
                   help="an .fmu, .ssp or system file whose FMUs give the units of a CSV's columns (repeatable)")
    p.set_defaults(run=run)


def read_result(path) -> tuple:
    """(structured array, units, discrete names) of a .csv or .npz result; ValueError names the file."""
    from cosim.formats.results import read_csv, read_npz

    path = Path(path)
    problem = regular_file_problem(path)
    if problem:
        raise ValueError(f"{path} {problem}")
    try:
        if path.suffix.lower() == ".npz":
            result, metadata = read_npz(path)
            return result, dict(metadata.get("units") or {}), list(metadata.get("discrete") or ())
        return read_csv(path), {}, []
    except (ValueError, KeyError, OSError) as error:  # json.JSONDecodeError is a ValueError
        text = " ".join(str(error).split()).removeprefix(f"{path}: ")  # said once
        raise ValueError(f"{path}: not a result file of phd-cosim: {text}") from None


def _check_line_count_from_header(path, patterns) -> None:
    """A CSV's chosen columns counted from its header alone, before any row is read: more than a figure takes is
    one line (cosim.formats.plotting.MAX_LINES); an .npz is counted by plot_result once loaded."""
    from cosim.formats.plotting import check_line_count, choose_names
    from cosim.platform.csv_rows import read_csv_header

    path = Path(path)
    if path.suffix.lower() == ".npz" or not path.is_file():
        return
    names = read_csv_header(path)
    if names and names[0] == "time":
        check_line_count(choose_names(names, patterns), str(path))


def csv_units(result, csv_path, sources) -> tuple[dict, list, list]:
    """(units, discrete names, components without an FMU) of a CSV's columns from the FMUs its header names:
    --units-from files, else COMPONENT.fmu beside the CSV or in the current folder."""
    from cosim.formats.sources import open_source
    from cosim.platform.tool_files import temporary_folder
    from cosim.formats.units import discrete_names, units_of

    fmus = {}
    with temporary_folder("plot") as fmu_dir:
        for source in sources:
            system, _, _, _ = open_source(source, fmu_dir)
            fmus.update({c.name: c.fmu for c in system.components})
        components = {n.partition(".")[0] for n in result.dtype.names if "." in n}
        for component in sorted(components - set(fmus)):
            for folder in (Path(csv_path).parent, Path.cwd()):
                if (folder / f"{component}.fmu").is_file():
                    fmus[component] = folder / f"{component}.fmu"
                    break
        names = result.dtype.names
        return units_of(fmus, names), discrete_names(fmus, names), sorted(components - set(fmus))


def unknown_units_hint(csv_path, missing: list) -> str:
    """The one note `plot` prints when a CSV's components have no FMU to take units from."""
    fmus = ", ".join(f"{c}.fmu" for c in missing)
    return (f"phd-cosim plot: note: no units for {', '.join(missing)} ({fmus} is neither beside {Path(csv_path).name} "
            "nor in the current folder), so they are drawn on an axis without a unit; give --units-from "
            "X.fmu|X.ssp|system.yaml")


def run(args: argparse.Namespace) -> int:
    from cosim.formats.plotting import FORMATS, plot_result
    from cosim.platform.globs import check_pattern
    from cosim.platform.output_path import check_output_file

    out = Path(args.out) if args.out else Path(args.result).with_suffix(".png")
    try:
        for pattern in args.variables:  # bad input before any work (PatternError is a ValueError)
            check_pattern(pattern, "variable")
        check_output_file(out, suffixes=FORMATS, inputs=(args.result,), what="figure")
        _check_line_count_from_header(args.result, args.variables)
        result, units, discrete = read_result(args.result)
        if len(result) == 0:
            raise ValueError(f"{args.result}: the result has no rows")
        if len(result.dtype.names) <= 1:
            raise ValueError(f"{args.result}: the result has no columns besides time; nothing to plot")
        if not units:
            units, discrete, missing = csv_units(result, args.result, args.units_from)
            if missing:
                print(unknown_units_hint(args.result, missing), file=sys.stderr)
        figure = plot_result(result, units, out, args.variables, show=args.show, discrete=discrete)
    except ValueError as error:
        print(f"phd-cosim plot: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(figure)
    return EXIT_OK
