"""Plot a result table: time [s] on x, one axis per unit, a legend with component.variable on each axis.

Drawn off-screen (matplotlib's Agg canvas) unless a window is asked for and a display exists; the figure's
format follows the file's suffix (.png, .svg, .pdf)."""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

FORMATS = (".png", ".svg", ".pdf")


def has_display() -> bool:
    """A window can be opened: a desktop platform, or X11/Wayland named in the environment."""
    return sys.platform in ("win32", "darwin") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def choose(result: np.ndarray, patterns: Sequence[str] = ()) -> list[str]:
    """The columns to plot: names or glob patterns, default every column but time; ValueError on no match."""
    import fnmatch

    columns = [n for n in result.dtype.names if n != "time"]
    if not patterns:
        return columns
    chosen: list[str] = []
    for pattern in patterns:
        matches = [c for c in columns if fnmatch.fnmatchcase(c, pattern)]
        if not matches:
            raise ValueError(f"variable {pattern!r} is not in the result; it has {columns}")
        chosen += [m for m in matches if m not in chosen]
    return chosen


def plot_result(result: np.ndarray, units: dict, path=None, variables: Sequence[str] = (),
                show: bool = False) -> Path | None:
    """Write the figure to `path` (if given) and open a window if `show` and a display exist."""
    if path is not None and Path(path).suffix.lower() not in FORMATS:
        raise ValueError(f"figure {path}: the suffix must be one of {', '.join(FORMATS)}")
    names = choose(result, variables)
    if not names:
        raise ValueError(f"{path or 'the result'}: the result has no columns besides time; nothing to plot")
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(units.get(name, ""), []).append(name)
    window = show and has_display()
    if window:
        import matplotlib.pyplot as plt

        figure = plt.figure(figsize=(8, 2.2 * len(groups) + 0.8))
    else:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        figure = Figure(figsize=(8, 2.2 * len(groups) + 0.8))
        FigureCanvasAgg(figure)
    axes = figure.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    t = result["time"]
    for ax, (unit, columns) in zip(axes, groups.items()):
        for name in columns:
            discrete = result.dtype[name].kind in "biu"  # Integers, Enumerations, Booleans: held between points
            ax.plot(t, result[name].astype(np.float64), label=name, drawstyle="steps-post" if discrete else "default")
        ax.set_ylabel(f"[{unit}]" if unit else "(no unit)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    figure.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(path, dpi=100)
    if window:
        import matplotlib.pyplot as plt

        plt.show()
    elif show:
        print("phd-cosim plot: no display, so no window (the figure is in the file)", file=sys.stderr)
    return Path(path) if path is not None else None
