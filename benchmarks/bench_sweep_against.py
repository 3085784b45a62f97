"""Serial sweep throughput of this checkout against another one (e.g. the commit an issue was measured at), side by
side: each round runs, in a fresh process per checkout and in alternating order, bench_sweep.py's sweep (T.4's PHD
and PD on the hardware-like loop, 1 s runs, 1 ms step) once to warm up (imports, FMU builds, numba's cache) and
once measured; prints runs/s and the CPU time per run of both (median and range over the rounds) and their ratio.

    python benchmarks/bench_sweep_against.py OTHER_CHECKOUT [--runs 2000] [--rounds 5] [--fmus native|python]

The children run with PYTHONPATH set to their checkout, so each imports its own `cosim`; the sweep file is the
same for both (bench_sweep.spec). The FMUs are built by each checkout from its own sources, into a temporary
folder per checkout, once.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
CHILD = """
import json, resource, sys, time
from pathlib import Path
sys.path.insert(0, {bench!r})
import bench_sweep
if {new_layout!r}:
    from cosim.fmus.choose import loop_fmus
else:  # older checkouts (an installed checkout's finder would fill in cosim.fmus from elsewhere)
    from cosim.sweep.plan import loop_fmus
from cosim.sweep.engine import run_sweep
fmus = loop_fmus({kind!r}, Path({fmu_dir!r}))
data = bench_sweep.spec({runs}, 1.0, {kind!r})
run_sweep(data, Path({out!r}) / "warm", serial=True, progress=False, fmus=fmus)
cpu, wall = time.process_time(), time.perf_counter()
summary = run_sweep(data, Path({out!r}) / "measured", serial=True, progress=False, fmus=fmus)
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
print(json.dumps({{"rate": summary["runs"] / wall, "cpu_us": 1e6 * cpu / summary["runs"]}}))
"""


def one(checkout: Path, folder: Path, runs: int, kind: str, k: int) -> dict:
    out = folder / f"{checkout.name}-{k}"
    code = CHILD.format(bench=str(HERE), kind=kind, fmu_dir=str(folder / f"fmu-{checkout.name}"), runs=runs,
                        out=str(out), new_layout=(checkout / "cosim" / "fmus" / "choose.py").is_file())
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    check = "import cosim, cosim.sweep.engine as e; print(e.__file__)"
    done = subprocess.run([sys.executable, "-c", code + "\n" + check.replace("; ", "\n")], env=env,
                          capture_output=True, text=True, timeout=900, cwd=folder)
    if done.returncode:
        raise SystemExit(f"{checkout}: the sweep failed:\n{done.stderr[-2000:]}")
    *_, measured, engine = done.stdout.strip().splitlines()
    if not Path(engine).resolve().is_relative_to(checkout):
        raise SystemExit(f"{checkout}: its sweep ran {engine}, not its own code")
    return json.loads(measured)


def spread(values: list[float], form: str) -> str:
    return f"{format(statistics.median(values), form)} ({format(min(values), form)}-{format(max(values), form)})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("other", type=Path, help="the checkout to compare with (its folder)")
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--fmus", choices=["native", "python"], default="native")
    args = parser.parse_args()
    this, other = HERE.parent, args.other.resolve()
    if not (other / "cosim").is_dir():
        raise SystemExit(f"{other}: not a checkout of this project (no cosim/ folder)")
    results: dict = {this: [], other: []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for checkout in ((this, other) if k % 2 == 0 else (other, this)):
                results[checkout].append(one(checkout, Path(tmp), args.runs, args.fmus, k))
    print(f"serial sweep of {args.runs} one-second runs ({args.fmus} FMUs), {args.rounds} rounds, median (range)\n")
    print("| checkout | runs/s | CPU per run [us] |\n|---|---|---|")
    for checkout, label in ((this, f"this ({this})"), (other, f"other ({other})")):
        ms = results[checkout]
        print(f"| {label} | {spread([m['rate'] for m in ms], '.1f')} | {spread([m['cpu_us'] for m in ms], '.0f')} |")
    ratios = [a["rate"] / b["rate"] for a, b in zip(results[this], results[other])]
    print(f"\n- this / other, runs/s: {statistics.median(ratios):.2f} (per round: {min(ratios):.2f}-{max(ratios):.2f})")


if __name__ == "__main__":
    main()
