"""`phd-cosim sweep FILE [--out DIR] [--scheduler ADDR] [--workers N] [--resume]` (and `phd-cosim run` on a sweep
file): check everything, run the sweep on dask, print where the table is. Exit codes: 0 done (failed runs are
rows of the table; 1 when every run failed), 1 the cluster cannot be used (unreachable, not a dask scheduler,
too few workers), 2 bad input, 130 interrupted, 143 terminated; --resume continues an interrupted sweep."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.cli.options import integer


from cosim.platform.text_forms import one_line

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def add_parser(sub) -> None:
    sweep = sub.add_parser("sweep", help="run a kind: sweep scenario on dask (local cores or a cluster)")
    sweep.add_argument("scenario", help="a kind: sweep .yaml, or the name of a bundled one (t4_map_bandwidth_delay)")
    sweep.add_argument("--out", default=None, help="output folder (default: out/sweep/<file name>)")
    sweep.add_argument("--scheduler", help="address of a running dask scheduler, e.g. tcp://10.0.0.5:8786 "
                                           "(default: $DASK_SCHEDULER_ADDRESS, else a local cluster)")
    sweep.add_argument("--workers", type=integer(), help="worker processes of the local cluster (default: the cores); "
                       "with --scheduler: wait for this many workers")
    sweep.add_argument("--serial", action="store_true", help="run in this process, without dask")
    sweep.add_argument("--resume", action="store_true", help="skip the runs already in the output folder")
    sweep.add_argument("--dashboard", action="store_true", help="serve the local cluster's dashboard on :8787")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")
    sweep.set_defaults(run=sweep_command)


def is_sweep_file(path) -> bool:
    from cosim.formats.yaml_files import load_yaml_file

    try:
        data = load_yaml_file(path)
    except ValueError:
        return False
    return isinstance(data, dict) and data.get("kind") == "sweep"


def sweep_command(args: argparse.Namespace) -> int:
    return run_sweep_file(args.scenario, args.out, scheduler=args.scheduler, workers=args.workers,
                          resume=args.resume, serial=args.serial, dashboard=args.dashboard, quiet=args.quiet)


def run_sweep_file(scenario: str, out: str | None, scheduler: str | None = None, workers: int | None = None,
                   resume: bool = False, serial: bool = False, dashboard: bool = False, quiet: bool = False,
                   command: str = "sweep") -> int:
    import cosim.checks  # noqa: F401 - registers kind: system and the expect: checks with the loader
    from cosim.errors import ScenarioError
    from cosim.experiments.loader import DATA, load_scenario
    from cosim.sweep.store import SweepOutputError

    def fail(message: str, code: int = EXIT_BAD_INPUT) -> int:
        print(f"phd-cosim {command}: {one_line(message)}", file=sys.stderr)
        return code

    path = Path(scenario)
    if not path.is_file() and (DATA / f"{scenario}.yaml").is_file():
        path = DATA / f"{scenario}.yaml"
    from cosim.sweep.cluster import (ClusterInputError, ClusterUnusableError, check_workers, scheduler_address,
                                     stall_seconds, wait_seconds)
    from cosim.sweep.engine import _check_serial

    try:  # the options, before any work: one line, exit 2
        if serial:
            _check_serial(scheduler, workers, dashboard)
        else:
            remote = scheduler_address(scheduler) is not None
            check_workers(workers, remote, dashboard)
            stall_seconds()
            if remote:
                wait_seconds()
    except ClusterInputError as error:
        return fail(error)
    try:
        spec = load_scenario(path)
    except ScenarioError as error:
        return fail(error)
    if spec["kind"] != "sweep":
        return fail(f"{path}: kind = {spec['kind']!r}; `sweep` runs kind: sweep files (use `phd-cosim run`)")
    folder = (Path(out) if out else Path("out") / "sweep" / path.stem).absolute()  # before any FMU code
    from cosim.platform.output_path import check_output_folder

    try:
        check_output_folder(folder)
    except ValueError as error:
        return fail(error)
    from cosim.sweep.engine import SweepInterrupted, run_sweep

    try:
        summary = run_sweep(spec, folder, scheduler=scheduler, workers=workers, resume=resume, serial=serial,
                            progress=not quiet, dashboard=dashboard)
    except SweepInterrupted as stop:  # one line (cosim.cli.exit_policy), exit 130 / 143: what is kept, and how on
        options = [("--scheduler", scheduler), ("--workers", workers)]
        again = ["phd-cosim", command, scenario, "--out", str(folder), "--resume",
                 *(["--serial"] if serial else []),
                 *[str(part) for flag, value in options if value is not None for part in (flag, value)]]
        import shlex

        stop.note = f"`{shlex.join(again)}` runs the other {stop.runs - stop.kept}"
        raise
    except (SweepOutputError, ValueError) as error:
        return fail(error)
    except ClusterUnusableError as error:  # reached or not, the cluster cannot run the sweep
        return fail(error, EXIT_FAILED)
    except BrokenPipeError:
        raise  # our standard output's reader went away (cosim.cli.program): not the cluster
    except OSError as error:  # the connection to the cluster broke during the sweep
        return fail(f"the dask cluster failed during the sweep: {error}", EXIT_FAILED)
    figure = ""
    if spec.get("figure"):
        from cosim.experiments.design_maps import design_map
        from cosim.sweep.store import read_results

        from cosim.sweep.spec import settle_of

        figure = ", " + design_map({"scenario": spec["name"], "figure": spec["figure"], "settle": settle_of(spec),
                                    "table": read_results(folder)}, folder / "map.png").name
    if not quiet:
        print(f"{summary['runs']} runs ({summary['ran']} run now, {summary['skipped']} already done, "
              f"{summary['failed']} failed) of {', '.join(summary['fmus'])} on {summary['workers']} "
              f"worker{'s' if summary['workers'] != 1 else ''}, "
              f"{summary['batch_size']} run{'s' if summary['batch_size'] != 1 else ''} per task, "
              f"in {summary['seconds']:.1f} s -> {folder}/results.csv, results.npz{figure}")
    if summary["runs"] and summary["failed"] == summary["runs"]:
        return fail(f"every run failed; the first error: {_first_error(folder)}", EXIT_FAILED)
    return EXIT_OK


def _first_error(folder: Path) -> str:
    from cosim.sweep.store import read_results

    errors = [e for e in read_results(folder)["error"] if e]
    return str(errors[0]) if errors else "(no error text)"
