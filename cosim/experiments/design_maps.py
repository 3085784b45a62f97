"""Design maps: per controller, a heat map of one metric (overshoot by default) over the two grid axes of a
sweep, unstable cells grey, the stability boundary drawn and the operating point marked (matplotlib)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.experiments.figure_files import pyplot
from cosim.platform.text_forms import plot_text


def _edges(centers: np.ndarray, log: bool = False) -> np.ndarray:
    """Cell edges halfway between grid values (the outer ones mirrored), for a non-uniform grid; on a log axis
    halfway in log."""
    if log:
        return np.exp(_edges(np.log(centers)))
    if len(centers) == 1:
        return np.array([centers[0] - 0.5, centers[0] + 0.5])
    middle = 0.5 * (centers[1:] + centers[:-1])
    return np.concatenate([[2 * centers[0] - middle[0]], middle, [2 * centers[-1] - middle[-1]]])


def map_grid(table: dict, figure: dict, controller=None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x values, y values [scaled], stable[y, x], color metric[y, x]) of one controller's runs."""
    x, y = figure["x"], figure["y"]
    mask = np.ones(len(table["index"]), bool) if controller is None else table["controller"] == controller
    xs, ys = np.unique(table[x["parameter"]][mask]), np.unique(table[y["parameter"]][mask])
    stable = np.full((len(ys), len(xs)), np.nan)
    color = np.full((len(ys), len(xs)), np.nan)
    metric = table[figure.get("color", "overshoot_pct")]
    for i in np.flatnonzero(mask):
        row = np.searchsorted(ys, table[y["parameter"]][i])
        column = np.searchsorted(xs, table[x["parameter"]][i])
        stable[row, column], color[row, column] = table["stable"][i], metric[i]
    return xs * x.get("scale", 1.0), ys * y.get("scale", 1.0), stable, color


def design_map(result: dict, path: Path) -> Path:
    """One panel per controller, `figure`'s color metric where the loop is stable, grey where it is not."""
    plt = pyplot()
    table, figure = result["table"], result["figure"]
    controllers = list(dict.fromkeys(table["controller"])) if "controller" in table else [None]
    metric = figure.get("color", "overshoot_pct")
    grids = {c: map_grid(table, figure, c) for c in controllers}
    finite = [g[3][(g[2] == 1.0) & np.isfinite(g[3])] for g in grids.values()]
    values = np.concatenate(finite) if finite else np.array([])
    vmin, vmax = (float(values.min()), float(values.max())) if len(values) else (0.0, 1.0)
    fig, axes = plt.subplots(1, len(controllers), figsize=(5.2 * len(controllers), 4.2), squeeze=False)
    mesh = None
    for ax, controller in zip(axes[0], controllers):
        xs, ys, stable, color = grids[controller]
        log_x, log_y = figure["x"].get("log", False), figure["y"].get("log", False)
        ex, ey = _edges(xs, log_x), _edges(ys, log_y)
        ax.pcolormesh(ex, ey, np.where(stable == 1.0, np.nan, 1.0), cmap="Greys", vmin=0, vmax=2.5)
        mesh = ax.pcolormesh(ex, ey, np.where(stable == 1.0, color, np.nan), cmap="viridis", vmin=vmin, vmax=vmax)
        if log_x:
            ax.set_xscale("log")
        if log_y:
            ax.set_yscale("log")
        if len(xs) * len(ys) <= 120:
            for r, yv in enumerate(ys):
                for c, xv in enumerate(xs):
                    text = f"{color[r, c]:.0f}" if stable[r, c] == 1.0 else "x"
                    ax.text(xv, yv, text, ha="center", va="center", fontsize=6,
                            color="white" if stable[r, c] == 1.0 else "black")
        known = stable[np.isfinite(stable)]  # all NaN when every run failed: no boundary, and no warning
        if len(known) and 0.0 < known.mean() < 1.0 and min(len(xs), len(ys)) >= 2:
            ax.contour(xs, ys, stable, levels=[0.5], colors="red", linewidths=1.5)
        point = figure.get("operating_point")
        if point:
            px = point.get(figure["x"]["parameter"]) * figure["x"].get("scale", 1.0)
            py = point.get(figure["y"]["parameter"]) * figure["y"].get("scale", 1.0)
            ax.plot(px, py, marker="*", color="red", markersize=14, markeredgecolor="white", linestyle="none",
                    label="operating point")
            ax.legend(loc="upper right", fontsize=7)
        ax.set_xlabel(plot_text(figure["x"].get("label", figure["x"]["parameter"])))  # names from the sweep file:
        ax.set_ylabel(plot_text(figure["y"].get("label", figure["y"]["parameter"])))  # drawn as written
        ax.set_title(plot_text(f"{controller or ''}: {int(np.nansum(stable))} of {stable.size} stable"), fontsize=9)
    fig.colorbar(mesh, ax=axes[0].tolist(), label=plot_text(f"{metric} where stable"))
    settle = result.get("settle")
    within = f" to {100 * settle['band']:g} % over the last {settle['window']:g} s of the run" if settle else ""
    fig.suptitle(plot_text(f"{result['scenario']}: {metric} where the step settles{within} (grey x: does not); "
                           "red: boundary"), fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
