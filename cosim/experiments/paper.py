"""`phd-cosim paper`: every scenario of the paper through the master and the FMUs, in parallel, then
results.json, report.md and the figures."""
from __future__ import annotations

import json
import sys
import time
from functools import partial
from pathlib import Path

from cosim.experiments.figures import figures_for
from cosim.experiments.loader import bundled_scenarios
from cosim.experiments.run import run_scenario
from cosim.fmus.choose import FMU_KINDS, build_fmus
from cosim.platform.folder_lock import hold_output_folder
from cosim.platform.tool_files import atomic_path
from cosim.platform.process_pool import run_jobs

ARRAYS = ("traces", "loops", "maps", "figure_files")  # figure data and file names, not written to results.json


def run_and_draw(path, fmus: dict, figures_out) -> dict:
    """run_scenario, then (if figures_out is a folder) its figures drawn there by the same process, so that the
    workers draw them in parallel with the other scenarios' runs; their names are under 'figure_files'."""
    result = run_scenario(path, fmus)
    if figures_out is not None:
        result["figure_files"] = [p.name for p in figures_for(result, Path(figures_out))]
    return result


COST_ORDER = ("map", "frequency", "t1_t3", "hysteresis", "stability")  # longest run + figures first


def _cost_rank(name: str) -> int:
    """Where a scenario file goes in the submission order: the longest first, so the two workers end together."""
    return next((i for i, part in enumerate(COST_ORDER) if part in name), len(COST_ORDER))


def run_all(paths, fmus: dict, workers: int, progress: bool = False, figures_out=None) -> list[dict]:
    """Results in the order of `paths`; the longest scenarios are submitted first. progress: a bar over the
    scenarios on stderr when it is a terminal. figures_out: a folder for each scenario's figures (run_and_draw)."""
    from tqdm import tqdm

    paths = list(paths)
    order = sorted(range(len(paths)), key=lambda i: _cost_rank(paths[i].name))
    on_terminal = progress and sys.stderr.isatty()
    with tqdm(total=len(paths), unit="scenario", leave=False, mininterval=0, disable=not on_terminal) as bar:
        return run_jobs(partial(run_and_draw, fmus=fmus, figures_out=figures_out), paths, workers, order,
                        progress=lambda done: bar.update(done - bar.n))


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


def write_paper(out_dir, workers: int = 2, scenarios=None, fmus: str = "python", progress: bool = False) -> dict:
    """Run the scenarios (default: all of the paper's) on the `fmus` kind of FMUs (see build_fmus), write
    everything under out_dir; returns results.json. progress: a bar over the scenarios on a terminal. out_dir is
    held for the whole run (cosim.platform.folder_lock): another process writing there is refused
    (FolderInUseError, a ValueError) before any run."""
    with hold_output_folder(out_dir, "paper" if scenarios is None else "run"):
        return _write_paper_held(Path(out_dir), workers, scenarios, fmus, progress)


def _write_paper_held(out: Path, workers: int, scenarios, fmus: str, progress: bool) -> dict:
    start = time.perf_counter()
    if fmus not in FMU_KINDS:
        raise ValueError(f"fmus = {fmus!r} is not known; choose one of {', '.join(FMU_KINDS)}")
    results = run_all(scenarios or bundled_scenarios(), build_fmus(out / "fmu", fmus), workers, progress, out)
    figures = [name for r in results for name in r["figure_files"]]
    data = json_results(results)
    data["runtime_s"] = time.perf_counter() - start
    with atomic_path(out / "results.json") as temporary:
        temporary.write_text(json.dumps(data, indent=1))
    from cosim.experiments.report import report_markdown

    chosen = None
    if scenarios is not None:  # `phd-cosim run`: the report describes the scenarios it ran, not the paper
        from cosim.experiments.loader import load_scenario

        chosen = [{"name": s["name"], "description": s.get("description"), "source": Path(s["source"]).name}
                  for s in map(load_scenario, scenarios)]
    with atomic_path(out / "report.md") as temporary:
        temporary.write_text(report_markdown(data, figures, chosen))
    return data
