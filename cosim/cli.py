"""The `phd-cosim` command: a thin layer over the library (one function per subcommand)."""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Sequence

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _build(args: argparse.Namespace) -> int:
    from fmu_src.build import build_controller
    from plants.build import build_plant

    print(build_controller(args.out))
    print(build_plant(args.out))
    return EXIT_OK


def _host_env(args: argparse.Namespace) -> int:
    from fmu_src.host_env import host_environment

    try:
        env = host_environment()
    except FileNotFoundError as error:
        print(f"phd-cosim host-env: {error}", file=sys.stderr)
        return EXIT_FAILED
    for name, value in env.items():
        print(f"export {name}={value}")
    return EXIT_OK


def _match(args: argparse.Namespace) -> int:
    from cosim.analysis.matching import match_pd

    try:
        m = match_pd(args.k_pd, args.b_pd, args.inertia)
    except ValueError as error:
        print(f"phd-cosim match: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        print(json.dumps(m.as_dict(), indent=2))
    else:
        print(f"PD  k_PD = {m.k_pd:g} N.m/rad, b_PD = {m.b_pd:g} N.m.s/rad on m = {m.inertia:g} kg.m2: "
              f"zeta = {m.zeta:.4f}")
        print(f"PHD beta  = {m.beta:.4f}          (eq. 12)")
        print(f"    k_PHD = {m.k_phd:.4f} N.m/rad  (eq. 13)")
        print(f"predicted overshoot        = {m.overshoot_pct:.3f} %     (eq. 6, any inertia)")
        print(f"damped natural frequency   = {m.damped_frequency:.4f} rad/s (eq. 10, at m = {m.inertia:g} kg.m2)")
    return EXIT_OK


def _parse_sets(items: Sequence[str]) -> dict[str, dict]:
    """['comp.var=value', ...] -> {comp: {var: int or float}}; ValueError names the bad item."""
    values: dict[str, dict] = {}
    for item in items:
        target, equals, text = item.partition("=")
        component, dot, variable = target.partition(".")
        if not (equals and dot and component and variable):
            raise ValueError(f"--set {item!r}: expected component.variable=number")
        try:
            number = int(text) if text.strip().lstrip("+-").isdigit() else float(text)
        except ValueError:
            raise ValueError(f"--set {item!r}: {text!r} is not a number") from None
        values.setdefault(component, {})[variable] = number
    return values


def _with_sets(system, sets: dict[str, dict]):
    from dataclasses import replace

    known = {c.name for c in system.components}
    for name in sets:
        if name not in known:
            raise ValueError(f"--set: no component named {name!r}; the system has {sorted(known)}")
    return replace(system, components=tuple(replace(c, start_values={**c.start_values, **sets.get(c.name, {})})
                                            for c in system.components))


def _export_ssp(args: argparse.Namespace) -> int:
    import tempfile

    from cosim.scenarios.standard_loop import standard_closed_loop
    from cosim.ssp import write_ssp
    from fmu_src.build import build_controller
    from plants.build import build_plant

    try:
        sets = _parse_sets(args.set)
    except ValueError as error:
        print(f"phd-cosim export-ssp: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    with tempfile.TemporaryDirectory() as build:
        system = standard_closed_loop(build_controller(build), build_plant(build), ctrl={"q_des": 1.0})
        try:
            system = _with_sets(system, sets)
            print(write_ssp(system, args.out, name="phd_closed_loop", stop_time=args.stop_time))
        except ValueError as error:
            print(f"phd-cosim export-ssp: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT
    return EXIT_OK


def _simulate(args: argparse.Namespace) -> int:
    import tempfile
    from dataclasses import replace
    from pathlib import Path

    from cosim.execution import PartialResultError, SimulationConfig, simulate
    from cosim.metadata import run_metadata
    from cosim.results import write_result
    from cosim.signals_file import read_signals_file, signals_file_for
    from cosim.slave import SimulationError
    from cosim.ssp import SspError, read_ssp
    from cosim.ssp.reader import default_experiment

    def fail(message: str, code: int) -> int:
        print(f"phd-cosim simulate: {message}", file=sys.stderr)
        return code

    with tempfile.TemporaryDirectory() as fmu_dir:
        try:
            system = _with_sets(read_ssp(args.system, fmu_dir), _parse_sets(args.set))
            start, stop = default_experiment(args.system)
            stop_time = args.stop_time if args.stop_time is not None else stop
            if stop_time is None:
                return fail(f"{args.system} has no DefaultExperiment stopTime: give --stop-time", EXIT_BAD_INPUT)
            signals_path = Path(args.signals) if args.signals else signals_file_for(args.system)
            if args.signals or signals_path.is_file():
                signals, record = read_signals_file(signals_path)
                system = replace(system, signals=signals, record=record or system.record)
            config = SimulationConfig(stop_time=stop_time, step=args.step, start_time=start or 0.0,
                                      algorithm=args.algorithm, progress=not args.quiet,
                                      discard_retries=args.discard_retries)
            config.steps()
            metadata = run_metadata(system, config)
        except (SspError, ValueError, OSError) as error:
            return fail(str(error), EXIT_BAD_INPUT)
        try:
            result = simulate(system, config)
        except PartialResultError as error:
            if len(error.result):
                write_result(error.result, args.out, {**metadata, "error": str(error)})
                print(f"{len(error.result)} rows recorded before the failure written to {args.out}", file=sys.stderr)
            return fail(str(error), EXIT_FAILED)
        except (SimulationError, ValueError) as error:
            return fail(str(error), EXIT_BAD_INPUT)
        write_result(result, args.out, {**metadata, "events": result.events})
    if not args.quiet:
        print(f"{len(result)} rows, t = {result['time'][0]:g} .. {result['time'][-1]:g} s, "
              f"{len(result.dtype.names) - 1} variables -> {args.out}")
        if result.events:
            print(f"{len(result.events)} discarded steps were retaken in substeps (listed in the .npz metadata)")
    return EXIT_OK


def _paper(args: argparse.Namespace) -> int:
    from cosim.paper import write_paper

    data = write_paper(args.out, workers=args.workers)
    print(f"{len(data['step'])} step runs, stability margins, impedance and loops in {data['runtime_s']:.1f} s "
          f"-> {args.out}/report.md, results.json and the figures")
    return EXIT_OK


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from cosim.paper import write_paper
    from cosim.scenarios.loader import DATA, ScenarioError, load_scenario

    path = Path(args.scenario)
    if not path.is_file() and (DATA / f"{args.scenario}.yaml").is_file():
        path = DATA / f"{args.scenario}.yaml"  # a bundled scenario by name, e.g. t1_t3_steps
    from cosim.sweep.command import is_sweep_file, run_sweep_file

    if is_sweep_file(path):
        return run_sweep_file(str(path), args.out, command="run")
    from cosim.execution import PartialResultError
    from cosim.slave import SimulationError

    try:
        load_scenario(path)
        write_paper(args.out, workers=1, scenarios=[path])
    except (ScenarioError, ValueError) as error:  # ConfigurationError is a ValueError too
        print(f"phd-cosim run: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (PartialResultError, SimulationError) as error:
        print(f"phd-cosim run: {path.name}: {error}", file=sys.stderr)
        return EXIT_FAILED
    print(f"{path.name} -> {args.out}/report.md, results.json and its figures")
    return EXIT_OK


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="phd-cosim", description="PHD impedance controller co-simulation")
    sub = parser.add_subparsers(dest="command", required=True)

    build = sub.add_parser("build", help="build PHDController.fmu and ArmPlant.fmu")
    build.add_argument("--out", default="build/fmu", help="output folder (default: build/fmu)")
    build.set_defaults(run=_build)

    host_env = sub.add_parser("host-env", help="environment a non-Python FMI host needs to run the FMUs")
    host_env.set_defaults(run=_host_env)

    export = sub.add_parser("export-ssp", help="the standard closed loop (unit step on q_des) as SSP, FMUs inside")
    export.add_argument("--out", default="system.ssp", help="SSP file to write (default: system.ssp)")
    export.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                        help="start value of a parameter or input, e.g. plant.J=1.0 (repeatable)")
    export.add_argument("--stop-time", type=float, default=2.0, help="DefaultExperiment stop time [s] (2)")
    export.set_defaults(run=_export_ssp)

    simulate = sub.add_parser("simulate", help="run any SSP (ours or another tool's) on this master")
    simulate.add_argument("system", help="the .ssp file")
    simulate.add_argument("--stop-time", type=float, help="stop time [s] (default: the SSP's DefaultExperiment)")
    simulate.add_argument("--step", type=float, required=True, help="macro step [s]; must divide the run")
    simulate.add_argument("--algorithm", choices=["gauss-seidel", "jacobi"], default="gauss-seidel")
    simulate.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                          help="override a start value (repeatable)")
    simulate.add_argument("--signals", help="signals file (default: SYSTEM.signals.yaml beside the SSP, if any)")
    simulate.add_argument("--out", default="results.csv", help="results: .csv or .npz (default: results.csv)")
    simulate.add_argument("--discard-retries", type=int, default=0, metavar="D",
                          help="retake a discarded step in up to 2**D substeps after rolling every FMU back (0)")
    simulate.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")
    simulate.set_defaults(run=_simulate)

    paper = sub.add_parser("paper", help="reproduce the paper's experiments: figures, report.md, results.json")
    paper.add_argument("--out", default="out/paper", help="output folder (default: out/paper)")
    paper.add_argument("--workers", type=int, default=2, help="processes to run the scenarios in (2)")
    paper.set_defaults(run=_paper)

    run = sub.add_parser("run", help="run one scenario file (or a bundled one by name) and write its results")
    run.add_argument("scenario", help="a scenario .yaml, or the name of a bundled one: " +
                     "t1_t3_steps, t4_hardware_steps, t4_stability, f1_frequency, hysteresis_loops")
    run.add_argument("--out", default="out/run", help="output folder (default: out/run)")
    run.set_defaults(run=_run)

    from cosim.sweep.command import add_parser as add_sweep_parser

    add_sweep_parser(sub)

    match = sub.add_parser("match", help="PHD gains matching a PD controller, eqs. (12)-(13)")
    match.add_argument("--k-pd", type=float, required=True, help="PD stiffness [N.m/rad]")
    match.add_argument("--b-pd", type=float, required=True, help="PD damping [N.m.s/rad]")
    match.add_argument("--inertia", type=float, required=True, help="nominal inertia [kg.m2]")
    match.add_argument("--json", action="store_true", help="print JSON instead of text")
    match.set_defaults(run=_match)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run a subcommand; anything unexpected is one line on stderr and exit code 1, never a traceback (set
    PHD_COSIM_TRACEBACK=1 to see it)."""
    args = make_parser().parse_args(argv)
    try:
        return args.run(args)
    except KeyboardInterrupt:
        print(f"phd-cosim {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as error:  # noqa: BLE001 - the last line of defence of a command-line tool
        if os.environ.get("PHD_COSIM_TRACEBACK"):
            raise
        print(f"phd-cosim {args.command}: {type(error).__name__}: {' '.join(str(error).split())}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
