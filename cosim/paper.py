"""`phd-cosim paper`: every scenario of the paper through the master and the FMUs, in parallel, then
results.json, report.md and the figures."""
from __future__ import annotations

import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from .figures import figures_for
from .results import atomic_path
from .scenarios.loader import bundled_scenarios
from .scenarios.run import run_scenario

ARRAYS = ("traces", "loops", "maps")  # figure data, not written to results.json


def build_fmus(folder: Path) -> dict:
    from fmu_src.build import build_controller
    from plants.build import build_plant

    return {"controller": str(build_controller(folder)), "plant": str(build_plant(folder))}


def run_all(paths, fmus: dict, workers: int) -> list[dict]:
    """Results in the order of `paths`; the longest scenarios are submitted first."""
    paths = list(paths)
    order = sorted(range(len(paths)), key=lambda i: ("map" not in paths[i].name, "stability" not in paths[i].name,
                                                     "frequency" not in paths[i].name))
    if workers <= 1:
        return [run_scenario(p, fmus) for p in paths]
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {i: pool.submit(run_scenario, paths[i], fmus) for i in order}
        return [futures[i].result() for i in range(len(paths))]


def json_results(results: list[dict]) -> dict:
    """The contract of results.json: step rows of every step scenario, frequency of F.1, plus extras."""
    merged: dict = {"step": [], "gains": []}
    for r in results:
        data = {k: v for k, v in r.items() if k not in ARRAYS}
        for key in ("step", "gains"):
            merged[key].extend(data.pop(key, []))
        for key in ("kind", "scenario", "source"):
            data.pop(key, None)
        merged.setdefault("sweeps", {}).update(data.pop("sweeps", {}))
        merged.update(data)
    return merged


def write_paper(out_dir, workers: int = 2, scenarios=None) -> dict:
    """Run the scenarios (default: all of the paper's), write everything under out_dir; returns results.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    fmus = build_fmus(out / "fmu")
    results = run_all(scenarios or bundled_scenarios(), fmus, workers)
    figures = [path.name for r in results for path in figures_for(r, out)]
    data = json_results(results)
    data["runtime_s"] = time.perf_counter() - start
    with atomic_path(out / "results.json") as temporary:
        temporary.write_text(json.dumps(data, indent=1))
    from .report import report_markdown

    chosen = None
    if scenarios is not None:  # `phd-cosim run`: the report describes the scenarios it ran, not the paper
        from .scenarios.loader import load_scenario

        chosen = [{"name": s["name"], "description": s.get("description"), "source": Path(s["source"]).name}
                  for s in map(load_scenario, scenarios)]
    with atomic_path(out / "report.md") as temporary:
        temporary.write_text(report_markdown(data, figures, chosen))
    return data
