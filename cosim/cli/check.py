"""`phd-cosim check PATH ...`: run every scenario with expectations, print one line per expectation, write JUnit
XML / Markdown / JSON reports; exit 0 when all pass, 1 when any fails, 2 for bad files or options (report paths
included, before any run), 3 when nothing was checked (every verdict SKIP)."""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from cosim.cli.options import integer
from cosim.platform.text_forms import one_line

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_NOTHING_CHECKED = 0, 1, 2, 3
MAX_WORKERS = 64   # --workers above this is refused; above the usable cores it is lowered to them
REPORTS = ("junit", "markdown", "json")
FMI_CHOICES = ("2", "3", "3-clocked")
FMU_NAMES = {"2": ("PHDController.fmu", "ArmPlant.fmu"), "3": ("PHDController_fmi3.fmu", "ArmPlant_fmi3.fmu"),
             "3-clocked": ("PHDController_clocked.fmu", "ArmPlant_fmi3.fmu")}


def add_parser(sub) -> None:
    check = sub.add_parser("check", help="run the expectations of scenario files (CI checks) and report them")
    check.add_argument("paths", nargs="+", metavar="PATH", help="scenario files or folders (searched recursively)")
    check.add_argument("--host", default="master", choices=["master", "ecos", "libcosim", "all"],
                       help="where the runs go: this project's master (default), ecos, libcosim, or all three (a host "
                            "that cannot run an FMU is skipped, one line saying which and why)")
    check.add_argument("-k", dest="pattern", metavar="PATTERN",
                       help="only expectations whose 'scenario :: run :: expectation' contains PATTERN "
                            "(case-insensitive; * ? [ make it a glob of the whole name)")
    check.add_argument("--junit", metavar="FILE", help="write JUnit XML (GitHub, GitLab, Jenkins)")
    check.add_argument("--markdown", metavar="FILE", help="write a Markdown summary (e.g. \"$GITHUB_STEP_SUMMARY\")")
    check.add_argument("--json", metavar="FILE", help="write the verdicts as JSON")
    check.add_argument("--out", metavar="DIR", help="also write each scenario's figures into DIR")
    check.add_argument("--fmi", choices=FMI_CHOICES, default="2",
                       help="the controller and plant of the step scenarios: 2 (PHDController.fmu, ArmPlant.fmu; "
                            "default), 3 (PHDController_fmi3.fmu, ArmPlant_fmi3.fmu) or 3-clocked "
                            "(PHDController_clocked.fmu, its clock's period set to the scenario's step, and "
                            "ArmPlant_fmi3.fmu; step scenarios only); a host that cannot run them is skipped, saying "
                            "why")
    check.add_argument("--fmu-dir", metavar="DIR",
                       help="use DIR's controller and plant of --fmi (DIR/PHDController.fmu, DIR/ArmPlant.fmu, ...) "
                            "and DIR/SignalSource.fmu instead of building them")
    check.add_argument("--workers", type=integer(1, MAX_WORKERS), default=2,
                       help=f"processes to run in (2; at most the usable cores, and at most {MAX_WORKERS})")
    check.set_defaults(run=run_check_holding_out)


def _fail(message: str, code: int) -> int:
    print(f"phd-cosim check: {one_line(message)}", file=sys.stderr)
    return code


def _fmus(fmu_dir: str | None, build_dir: str, fmi: str = "2") -> dict:
    """{'controller', 'plant', 'signal_source'} of --fmi, from --fmu-dir or built; for 3-clocked also
    'sample_at_step' (cosim.checks.execute sets the clock's period to each run's step)."""
    from cosim.fmus.build import build_signal_source

    extra = {"sample_at_step": True} if fmi == "3-clocked" else {}
    if fmu_dir:
        controller, plant = FMU_NAMES[fmi]
        fmus = {"controller": str(Path(fmu_dir) / controller), "plant": str(Path(fmu_dir) / plant)}
        for path in fmus.values():
            if not Path(path).is_file():
                raise FileNotFoundError(f"--fmu-dir {fmu_dir}: {Path(path).name} is not there")
        source = Path(fmu_dir) / "SignalSource.fmu"
        return {**fmus, "signal_source": str(source if source.is_file() else build_signal_source(build_dir)),
                **extra}
    if fmi == "2":
        from cosim.fmus.choose import build_fmus

        fmus = build_fmus(Path(build_dir))
    else:
        from cosim.fmus.native_fmi3 import build_controller_clocked, build_controller_fmi3, build_plant_fmi3

        controller = build_controller_clocked if fmi == "3-clocked" else build_controller_fmi3
        fmus = {"controller": str(controller(build_dir)), "plant": str(build_plant_fmi3(build_dir))}
    return {**fmus, "signal_source": str(build_signal_source(build_dir)), **extra}


def _write(path: str, data) -> None:
    """A report: a regular file (or a new one) is replaced atomically; a device or FIFO is written through, in full,
    once; this process's own stream (/dev/stdout, /dev/fd/N) gets it after what the command printed there."""
    from cosim.platform.output_path import own_stream
    from cosim.platform.tool_files import atomic_path

    data = data if isinstance(data, bytes) else data.encode("utf-8")
    fd = own_stream(path)
    if fd is not None:
        sys.stdout.flush()
        sys.stderr.flush()
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        return
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as f:  # a device or FIFO: opened once, everything written, closed
            f.write(data)


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _inputs(args: argparse.Namespace, checked: list) -> list:
    """Every file the command reads: scenario files (and the YAML files beside them), their SSPs, --fmu-dir's
    FMUs."""
    from cosim.checks.runner import scenario_files

    files = list(scenario_files(args.paths))
    for c in checked:
        if c.scenario.get("ssp"):
            files.append(c.path.parent / c.scenario["ssp"])
    if args.fmu_dir:
        files += [Path(args.fmu_dir) / name for name in (*FMU_NAMES[args.fmi], "SignalSource.fmu")]
    return files


def _check_outputs(args: argparse.Namespace, inputs: list, checked: list = ()) -> None:
    """Every report path and --out, before anything runs (OutputPathError, one line)."""
    from cosim.platform.output_path import check_output_folder, check_report_file

    given = {f"--{option}": getattr(args, option) for option in REPORTS if getattr(args, option) is not None}
    for i, (option, path) in enumerate(given.items()):
        check_report_file(path, option, inputs, others=dict(list(given.items())[:i]))
    if args.out is not None:
        check_output_folder(args.out)
        _check_not_owned(given, args.out, checked)


def _check_not_owned(reports: dict, out: str, checked: list) -> None:
    """No report is a file the tool owns inside --out: a figure this check writes there (it would replace the
    report) or the folder's lock file (removed when the check ends); OutputPathError, one line."""
    from cosim.experiments.figures import figure_names
    from cosim.platform.folder_lock import LOCK_NAME
    from cosim.platform.output_path import OutputPathError, own_stream

    folder = Path(os.path.realpath(out))
    owned = {folder / LOCK_NAME: f"the lock file of --out {out}, removed when the check ends"}
    for c in checked:
        for name in figure_names(c.scenario.get("kind"), str(c.scenario.get("name", "")),
                                 c.scenario.get("inertias") or ()):
            owned.setdefault(folder / name, f"the figure {name} this check writes into --out {out} (after the "
                                            f"reports, replacing them)")
    for option, path in reports.items():
        if own_stream(path) is None and Path(os.path.realpath(path)) in owned:
            raise OutputPathError(f"{option} {path}: is {owned[Path(os.path.realpath(path))]}; give the report a "
                                  f"file of its own")


def run_check_holding_out(args: argparse.Namespace) -> int:
    """run_check with --out DIR held for the whole run (cosim.platform.folder_lock): a second check given the same
    folder is refused in one line (exit 2) before any run."""
    import contextlib

    from cosim.platform.folder_lock import FolderInUseError, hold_output_folder
    from cosim.platform.output_path import OutputPathError, check_output_folder

    with contextlib.ExitStack() as stack:
        if args.out:
            try:
                check_output_folder(args.out)  # what is wrong with the path is said first, then whether it is held
                stack.enter_context(hold_output_folder(args.out, "check"))
            except (FolderInUseError, OutputPathError) as error:
                return _fail(str(error), EXIT_BAD_INPUT)
            except OSError as error:
                return _fail(f"--out {args.out}: cannot be used as a folder: {error.strerror or error}",
                             EXIT_BAD_INPUT)
        return run_check(args)


def run_check(args: argparse.Namespace) -> int:
    from cosim.checks.reporters import json_report, junit_xml, markdown, summary_line, table
    from cosim.checks.runner import CheckRunError, load_checks, run_checks
    from cosim.errors import ScenarioError
    from cosim.platform.output_path import OutputPathError

    from cosim.platform.globs import PatternError, check_pattern, shown_pattern

    try:
        check_pattern(args.pattern or "", "-k")
    except PatternError as error:
        return _fail(str(error), EXIT_BAD_INPUT)
    try:
        skipped: list[str] = []
        checked = load_checks(args.paths, args.pattern, skipped)
        _check_outputs(args, _inputs(args, checked), checked)
    except (ScenarioError, FileNotFoundError, OutputPathError) as error:
        return _fail(str(error), EXIT_BAD_INPUT)
    cores = _usable_cores()
    workers = min(args.workers, cores)
    if workers < args.workers:
        skipped.append(f"--workers {args.workers}: {cores} usable core{'s' if cores != 1 else ''}, so "
                       f"{workers} process{'es' if workers != 1 else ''}")
    if not checked:
        where = ", ".join(args.paths)
        which = f" matching -k {shown_pattern(args.pattern)}" if args.pattern else \
            " (scenario files state them under expect:)"
        return _fail(f"no expectations found in {where}{which}", EXIT_BAD_INPUT)
    if args.fmi == "3-clocked":  # the clock's period follows the step of a step scenario's runs only
        other = next((c for c in checked if c.scenario["kind"] not in ("step", "system")), None)
        if other is not None:
            return _fail(f"{other.path}: --fmi 3-clocked runs step scenarios (and system scenarios, whose SSP names "
                         f"its FMUs) only, as the clock's period is set to the scenario's step; this is a "
                         f"{other.scenario['kind']} scenario: check it with --fmi 2 or 3", EXIT_BAD_INPUT)
    if args.out:
        from cosim.experiments.figures import check_distinct_figures

        try:  # before any run: two scenarios must not write one figure file
            check_distinct_figures((c.scenario, c.path) for c in checked)
        except ValueError as error:
            return _fail(str(error), EXIT_BAD_INPUT)
    hosts = ("master", "ecos", "libcosim") if args.host == "all" else (args.host,)
    with tempfile.TemporaryDirectory(prefix="phd_cosim_check_fmus_") as build:
        try:
            fmus = _fmus(args.fmu_dir, build, args.fmi)
            report = run_checks(checked, fmus, hosts, workers=workers, pattern=args.pattern)
        except CheckRunError as error:
            return _fail(str(error), EXIT_BAD_INPUT if error.bad_input else EXIT_FAILED)
        except FileNotFoundError as error:
            return _fail(str(error), EXIT_BAD_INPUT)
    verdicts = report.verdicts
    print(table(verdicts))
    for note in skipped + report.notes:
        print(f"note: {one_line(note)}")
    print(summary_line(verdicts, report.seconds))
    seconds = {str(c.path): c.seconds for c in report.scenarios}
    unwritten = []
    for option, make in (("junit", lambda: junit_xml(verdicts, seconds)),
                         ("markdown", lambda: markdown(verdicts, report.seconds)),
                         ("json", lambda: json_report(verdicts, report.seconds))):
        if getattr(args, option) is not None:
            try:
                _write(getattr(args, option), make())
            except OSError as error:  # checked before the run, so the disk or a permission changed since
                unwritten.append(f"--{option} {getattr(args, option)}: not written: {error.strerror or error}")
    if args.out:
        from cosim.experiments.figures import figures_for

        for c in report.scenarios:
            if c.result is not None:
                figures_for(c.result, Path(args.out))
    for line in unwritten:
        print(f"phd-cosim check: {line}", file=sys.stderr)
    if any(v.status == "FAIL" for v in verdicts) or unwritten:
        return EXIT_FAILED
    if all(v.status == "SKIP" for v in verdicts):
        what = f"all {len(verdicts)} verdicts were skipped" if verdicts else f"no verdict for --host {args.host}"
        print(f"phd-cosim check: nothing was checked: {what} (exit {EXIT_NOTHING_CHECKED})", file=sys.stderr)
        return EXIT_NOTHING_CHECKED
    return EXIT_OK
