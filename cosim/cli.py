"""The `phd-cosim` command: a thin layer over the library (one function per subcommand)."""
from __future__ import annotations

import argparse
import json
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


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="phd-cosim", description="PHD impedance controller co-simulation")
    sub = parser.add_subparsers(dest="command", required=True)

    build = sub.add_parser("build", help="build PHDController.fmu and ArmPlant.fmu")
    build.add_argument("--out", default="build/fmu", help="output folder (default: build/fmu)")
    build.set_defaults(run=_build)

    host_env = sub.add_parser("host-env", help="environment a non-Python FMI host needs to run the FMUs")
    host_env.set_defaults(run=_host_env)

    match = sub.add_parser("match", help="PHD gains matching a PD controller, eqs. (12)-(13)")
    match.add_argument("--k-pd", type=float, required=True, help="PD stiffness [N.m/rad]")
    match.add_argument("--b-pd", type=float, required=True, help="PD damping [N.m.s/rad]")
    match.add_argument("--inertia", type=float, required=True, help="nominal inertia [kg.m2]")
    match.add_argument("--json", action="store_true", help="print JSON instead of text")
    match.set_defaults(run=_match)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
