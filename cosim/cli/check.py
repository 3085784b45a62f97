"""`phd-cosim check PATH ...`: run every scenario with expectations, print one line per expectation, write JUnit
XML / Markdown / JSON reports; exit 0 when all pass, 1 when any fails, 2 for bad files or options."""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def add_parser(sub) -> None:
    check = sub.add_parser("check", help="run the expectations of scenario files (CI checks) and report them")
    check.add_argument("paths", nargs="+", metavar="PATH", help="scenario files or folders (searched recursively)")
    check.add_argument("--host", default="master", choices=["master", "ecos", "libcosim", "all"],
                       help="where the runs go: this project's master (default), ecos, libcosim, or all three")
    check.add_argument("-k", dest="pattern", metavar="PATTERN",
                       help="only expectations whose 'scenario :: run :: expectation' contains PATTERN "
                            "(case-insensitive; * ? [ make it a glob of the whole name)")
    check.add_argument("--junit", metavar="FILE", help="write JUnit XML (GitHub, GitLab, Jenkins)")
    check.add_argument("--markdown", metavar="FILE", help="write a Markdown summary (e.g. \"$GITHUB_STEP_SUMMARY\")")
    check.add_argument("--json", metavar="FILE", help="write the verdicts as JSON")
    check.add_argument("--out", metavar="DIR", help="also write each scenario's figures into DIR")
    check.add_argument("--fmu-dir", metavar="DIR",
                       help="use DIR/PHDController.fmu, DIR/ArmPlant.fmu (and DIR/SignalSource.fmu) instead of "
                            "building them")
    check.add_argument("--workers", type=int, default=2, help="processes to run in (2)")
    check.set_defaults(run=run_check_holding_out)


def _fail(message: str, code: int) -> int:
    print(f"phd-cosim check: {message}", file=sys.stderr)
    return code


def _fmus(fmu_dir: str | None, build_dir: str) -> dict:
    from cosim.fmus.build import build_signal_source

    if fmu_dir:
        fmus = {"controller": str(Path(fmu_dir) / "PHDController.fmu"), "plant": str(Path(fmu_dir) / "ArmPlant.fmu")}
        for path in fmus.values():
            if not Path(path).is_file():
                raise FileNotFoundError(f"--fmu-dir {fmu_dir}: {Path(path).name} is not there")
        source = Path(fmu_dir) / "SignalSource.fmu"
        return {**fmus, "signal_source": str(source if source.is_file() else build_signal_source(build_dir))}
    from cosim.fmus.choose import build_fmus

    return {**build_fmus(Path(build_dir)), "signal_source": str(build_signal_source(build_dir))}


def _write(path: str, text) -> None:
    from cosim.platform.tool_files import atomic_path

    target = Path(path)
    if str(target).startswith("/dev/") or not target.parent.exists():  # a special file: write straight through
        mode = "ab" if isinstance(text, bytes) else "a"
        with open(target, mode) as f:
            f.write(text)
        return
    with atomic_path(target) as temporary:
        temporary.write_bytes(text) if isinstance(text, bytes) else temporary.write_text(text)


def run_check_holding_out(args: argparse.Namespace) -> int:
    """run_check with --out DIR held for the whole run (cosim.platform.folder_lock): a second check given the same
    folder is refused in one line (exit 2) before any run."""
    import contextlib

    from cosim.platform.folder_lock import FolderInUseError, hold_output_folder

    with contextlib.ExitStack() as stack:
        if args.out:
            try:
                stack.enter_context(hold_output_folder(args.out, "check"))
            except FolderInUseError as error:
                return _fail(str(error), EXIT_BAD_INPUT)
            except OSError as error:
                return _fail(f"--out {args.out}: cannot be used as a folder: {error.strerror or error}",
                             EXIT_BAD_INPUT)
        return run_check(args)


def run_check(args: argparse.Namespace) -> int:
    from cosim.checks.reporters import json_report, junit_xml, markdown, summary_line, table
    from cosim.checks.runner import CheckRunError, load_checks, run_checks
    from cosim.errors import ScenarioError

    if args.workers < 1:
        return _fail(f"--workers {args.workers}: must be an integer >= 1", EXIT_BAD_INPUT)
    for option in ("junit", "markdown", "json"):
        path = getattr(args, option)
        if path and not (Path(path).parent.is_dir() or Path(path).parent == Path("")):
            return _fail(f"--{option} {path}: the folder {Path(path).parent} does not exist", EXIT_BAD_INPUT)
    try:
        skipped: list[str] = []
        checked = load_checks(args.paths, args.pattern, skipped)
    except (ScenarioError, FileNotFoundError) as error:
        return _fail(str(error), EXIT_BAD_INPUT)
    if not checked:
        where = ", ".join(args.paths)
        return _fail(f"no expectations found in {where}" + (f" matching -k {args.pattern!r}" if args.pattern else
                                                            " (scenario files state them under expect:)"),
                     EXIT_BAD_INPUT)
    hosts = ("master", "ecos", "libcosim") if args.host == "all" else (args.host,)
    with tempfile.TemporaryDirectory(prefix="phd_cosim_check_fmus_") as build:
        try:
            fmus = _fmus(args.fmu_dir, build)
            report = run_checks(checked, fmus, hosts, workers=args.workers, pattern=args.pattern)
        except CheckRunError as error:
            return _fail(str(error), EXIT_BAD_INPUT if error.bad_input else EXIT_FAILED)
        except FileNotFoundError as error:
            return _fail(str(error), EXIT_BAD_INPUT)
    verdicts = report.verdicts
    print(table(verdicts))
    for note in skipped + report.notes:
        print(f"note: {note}")
    print(summary_line(verdicts, report.seconds))
    seconds = {str(c.path): c.seconds for c in report.scenarios}
    if args.junit:
        _write(args.junit, junit_xml(verdicts, seconds))
    if args.markdown:
        _write(args.markdown, markdown(verdicts, report.seconds))
    if args.json:
        _write(args.json, json_report(verdicts, report.seconds))
    if args.out:
        from cosim.experiments.figures import figures_for

        for c in report.scenarios:
            if c.result is not None:
                figures_for(c.result, Path(args.out))
    return EXIT_FAILED if any(v.status == "FAIL" for v in verdicts) else EXIT_OK
