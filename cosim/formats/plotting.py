"""Plot a result table: time [s] on x, one axis per unit, a legend with component.variable on each axis.

Drawn off-screen (matplotlib's Agg canvas) unless a window is asked for and a display exists; the figure's
format follows the file's suffix (.png, .svg, .pdf)."""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from cosim.platform.text_forms import plot_text as literal_text

FORMATS = (".png", ".svg", ".pdf")


def has_display() -> bool:
    """A window can be opened: a desktop platform, or X11/Wayland named in the environment."""
    return sys.platform in ("win32", "darwin") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


MAX_LINES = 200  # lines in one figure: 2000 took 8.6 s to draw, 11,111 over a minute, and no legend reads them


def check_line_count(names: Sequence[str], where: str) -> None:
    """ValueError (one line, naming `where` and the count) when `names` are more lines than one figure takes."""
    if len(names) > MAX_LINES:
        raise ValueError(f"{where}: {len(names)} lines to draw; a figure takes at most {MAX_LINES}: choose the "
                         "columns with VAR patterns (e.g. phd-cosim plot RESULT 'plant.*' 'ctrl.tau')")


def choose(result: np.ndarray, patterns: Sequence[str] = ()) -> list[str]:
    """The columns to plot: names or glob patterns, default every column but time; ValueError on no match."""
    return choose_names(result.dtype.names, patterns)


def choose_names(names: Sequence[str], patterns: Sequence[str] = ()) -> list[str]:
    """choose() on a result's column names (its header alone)."""
    from cosim.platform.globs import glob_filter

    columns = [n for n in names if n != "time"]
    if not patterns:
        return columns
    chosen: dict[str, None] = {}  # ordered and linear: `*` over 100,000 columns
    for pattern in patterns:
        matches = glob_filter(columns, pattern, "variable")
        if not matches:
            shown = columns if len(columns) <= 20 else columns[:20] + [f"... ({len(columns)} columns)"]
            raise ValueError(f"variable {pattern!r} is not in the result; it has {shown}")
        chosen.update(dict.fromkeys(matches))
    return list(chosen)


def plot_result(result: np.ndarray, units=None, path=None, variables: Sequence[str] = (), show: bool = False,
                discrete: Iterable[str] | None = None):
    """Draw `result` (time [s] on x, one axis per unit) and write the figure to `path` (if given; returns the
    path) or return the matplotlib Figure (path None: a notebook shows it); open a window if `show` and a display
    exist. Discrete variables are drawn as steps (drawstyle 'steps-post', each value held until the next sample):
    every column that is not floating point (Integer, Enumeration, Boolean fields), and the names in `discrete`.

    `units`: None (the result's own `units` and `discrete`, as cosim.simulate attaches them), a dict
    {column: unit}, an .fmu, .ssp or system file (str or Path) whose FMUs give units and discreteness (like
    `phd-cosim plot --units-from`), an fmpy ModelDescription, or a list of files and model descriptions."""
    if path is not None and Path(path).suffix.lower() not in FORMATS:
        raise ValueError(f"figure {path}: the suffix must be one of {', '.join(FORMATS)}")
    names = choose(result, variables)
    if not names:
        raise ValueError(f"{path or 'the result'}: the result has no columns besides time; nothing to plot")
    check_line_count(names, f"figure {path}" if path is not None else "the figure")
    units, found_discrete = resolve_units(result, units)
    steps = set(found_discrete if discrete is None else discrete) | {
        name for name in names if result.dtype[name].kind not in "fc"}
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
            ax.plot(t, np.asarray(result[name], dtype=np.float64), label=literal_text(name),
                    drawstyle="steps-post" if name in steps else "default")
        ax.set_ylabel(literal_text(f"[{unit}]") if unit else "(no unit)")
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
    return Path(path) if path is not None else figure


def resolve_units(result: np.ndarray, units) -> tuple[dict, list]:
    """({column: unit}, discrete columns) from plot_result's `units` argument (see there); ValueError names a
    value that is none of the kinds allowed."""
    if units is None:
        own = getattr(result, "units", None)
        if not own:
            import warnings

            warnings.warn("plot_result: the result carries no units, so every variable goes on one axis; give "
                          "units= a dict, an .fmu, .ssp or system file, or a model description", stacklevel=3)
        return dict(own or {}), list(getattr(result, "discrete", ()) or ())
    if isinstance(units, dict):
        return dict(units), list(getattr(result, "discrete", ()) or ())
    found_units: dict = {}
    found_discrete: list = []
    for source in (units if isinstance(units, (list, tuple)) else [units]):
        if hasattr(source, "modelVariables"):  # an fmpy ModelDescription: qualified and bare names (fmpy's results)
            from cosim.formats.units import model_description_facts

            identifier = (source.coSimulation or source.modelExchange).modelIdentifier
            for prefix in (identifier, None):
                more_units, more_discrete = model_description_facts(source, prefix)
                found_units.update(more_units)
                found_discrete += more_discrete
        elif isinstance(source, (str, os.PathLike)):
            more_units, more_discrete = file_units(result.dtype.names, source)
            found_units.update(more_units)
            found_discrete += more_discrete
        else:
            raise ValueError(f"plot_result: units={source!r} is not allowed; give a dict {{column: unit}}, an .fmu, "
                             ".ssp or system file, an fmpy ModelDescription, or a list of files and descriptions")
    return found_units, found_discrete


def file_units(names: Sequence[str], source) -> tuple[dict, list]:
    """(units, discrete names) of the columns `names` from the FMUs of an .fmu, .ssp or system file."""
    from cosim.formats.sources import open_source
    from cosim.formats.units import discrete_names, units_of
    from cosim.platform.tool_files import temporary_folder

    with temporary_folder("plot") as fmu_dir:
        system, _, _, _ = open_source(source, fmu_dir)
        fmus = {c.name: c.fmu for c in system.components}
        return units_of(fmus, names), discrete_names(fmus, names)
