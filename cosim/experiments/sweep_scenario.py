"""A sweep as a scenario of `phd-cosim paper` / `run`: all its runs in this process (paper spreads its scenario
files over the cores already), the table under the output folder, and a summary for results.json."""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from cosim.sweep.engine import run_sweep
from cosim.fmus.choose import loop_fmus
from cosim.sweep.spec import STANDARD_LOOP, settle_of
from cosim.sweep.store import read_results

TABLE_ROWS_IN_JSON = 1000  # sweeps up to this size carry their whole table in results.json


def run_sweep_scenario(scenario: dict, fmus: dict, out=None) -> dict:
    """Run the sweep serially into out (default: a temporary folder); 'maps' holds the table for the figures.
    fmus: the pythonfmu loop, used unless the scenario's `fmus` (default auto) takes the native C twins."""
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(out) if out else Path(scratch)
        chosen = None
        if scenario["system"] == STANDARD_LOOP:
            chosen = loop_fmus(scenario.get("fmus", "auto"), Path(scratch) / "fmu", python=fmus)
        used = run_sweep(scenario, folder, serial=True, progress=False, fmus=chosen)["fmus"]
        table = read_results(folder)
    summary = {**sweep_summary(scenario, table), "fmus": used}
    return {"scenario": scenario["name"], "kind": "sweep", "sweeps": {scenario["name"]: summary},
            "maps": [{"scenario": scenario["name"], "figure": scenario.get("figure", {}), "table": table,
                      "settle": settle_of(scenario)}]}


def sweep_summary(scenario: dict, table: dict) -> dict:
    """Counts, and per controller (if varied) the stability boundary along the figure's x axis for each y, and
    the row at the operating point."""
    summary: dict = {"runs": int(len(table["index"])), "failed": int(np.sum(table["status"] != "ok")),
                     "settle": settle_of(scenario), "stop_time_s": scenario["simulation"]["stop_time"]}
    figure = scenario.get("figure")
    if figure:
        groups = list(dict.fromkeys(table["controller"])) if "controller" in table else [None]
        summary["axes"] = {axis: {"parameter": figure[axis]["parameter"], "scale": figure[axis].get("scale", 1.0),
                                  "label": figure[axis].get("label", figure[axis]["parameter"])}
                           for axis in ("x", "y")}
        summary["controllers"] = {str(g): _map_summary(table, figure, g) for g in groups}
    if summary["runs"] <= TABLE_ROWS_IN_JSON:
        summary["rows"] = [{name: _json(table[name][i]) for name in table if name != "wall_time_s"}
                           for i in range(summary["runs"])]  # results.json: no machine-dependent numbers
    return summary


def _map_summary(table: dict, figure: dict, controller) -> dict:
    mask = np.ones(len(table["index"]), bool) if controller is None else table["controller"] == controller
    x, y = figure["x"]["parameter"], figure["y"]["parameter"]
    stable = table["stable"][mask] == 1.0
    boundary = []
    for value in np.unique(table[y][mask]):
        at = table[y][mask] == value
        xs = table[x][mask][at & stable]
        boundary.append({y: float(value), f"lowest_stable_{x}": float(xs.min()) if len(xs) else None,
                         f"highest_stable_{x}": float(xs.max()) if len(xs) else None})
    result = {"runs": int(mask.sum()), "stable_runs": int(stable.sum()), "boundary": boundary}
    point = figure.get("operating_point")
    if point:
        at = mask.copy()
        for name, value in point.items():
            at &= np.isclose(table[name], value, rtol=1e-9, atol=0.0)
        if at.any():
            i = int(np.flatnonzero(at)[0])
            result["operating_point"] = {name: _json(table[name][i]) for name in table
                                         if name not in ("index", "error", "wall_time_s")}
    return result


def _json(value):
    if isinstance(value, (np.floating, float)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return str(value)
