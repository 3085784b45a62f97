"""PNG figures of the paper's experiments from scenario results (matplotlib through figure_files, on first use)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.experiments.design_maps import design_map
from cosim.experiments.figure_files import pyplot, save as save_figure
from cosim.platform.text_forms import plot_text

COLORS = {"PHD": "tab:blue", "PD": "tab:orange"}


MAX_LINE_POINTS = 2000  # a panel is a few hundred pixels wide: more points per line cannot be seen


def drawable(x, y, max_points: int = MAX_LINE_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) thinned to at most ~max_points for drawing a line: in each of max_points/2 consecutive buckets the
    lowest and the highest sample, in time order, plus the first and last, so peaks (an overshoot) and the final
    value are drawn exactly where they are."""
    x, y = np.asarray(x), np.asarray(y)
    n = len(y)
    if n <= max_points:
        return x, y
    size = -(-n // (max_points // 2))
    padded = np.concatenate([y, np.full(size * -(-n // size) - n, y[-1])]).reshape(-1, size)
    base = np.arange(len(padded)) * size
    keep = np.unique(np.concatenate([[0, n - 1], base + padded.argmin(axis=1), base + padded.argmax(axis=1)]))
    keep = keep[keep < n]
    return x[keep], y[keep]


def _label_grid(axes, xlabel: str, ylabel: str) -> None:
    """Axis labels on the bottom row and the left column of a grid of axes."""
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)


def overshoot_text(overshoot_pct: float) -> str:
    """'12.3 %', or 'no overshoot' for a response that never passes its target (not '-0.0 %')."""
    return "no overshoot" if overshoot_pct <= 0.0 else f"{overshoot_pct:.1f} %"


def hysteresis_loops(result: dict, path: Path) -> Path:
    """Fig. 1: tau against dq for the reference setting and the nu, delta, beta variations."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(8, 6.5), sharex=True, sharey=True)
    for ax, loop, row in zip(axes.flat, result["loops"], result["hysteresis"]):
        ax.plot(np.append(loop["dq"], loop["dq"][0]), np.append(loop["tau"], loop["tau"][0]), color="tab:blue")
        # the period's first sample closes the loop (the samples stop one step short of t = T)
        ax.set_title(plot_text(f"{loop['name']}: beta={row['beta']}, delta={row['delta']}, nu={row['nu']}"), fontsize=9)
        ax.text(0.03, 0.92, f"dissipated {row['dissipated_energy_J']:.2f} J/period", transform=ax.transAxes,
                fontsize=8)
        ax.grid(alpha=0.3)
    _label_grid(axes, "dq = q_des - q [rad]", "tau [N.m]")
    fig.suptitle("Fig. 1 - PHD hysteresis loops over one period of q = a cos(w t)")
    return save_figure(fig, path)


def phases(result: dict, path: Path) -> Path:
    """Fig. 2: the reference loop by phase (reactive / proactive) and its time response."""
    plt = pyplot()
    loop = result["loops"][0]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for phase, color in (("reactive", "tab:red"), ("proactive", "tab:green")):
        mask = loop["phase"] == phase
        left.scatter(loop["dq"][mask], loop["tau"][mask], s=2, color=color, label=f"{phase} phase")
    left.set_xlabel("dq [rad]")
    left.set_ylabel("tau [N.m]")
    left.legend(loc="upper left", fontsize=8)
    left.set_title("(a) phases; the transitions are at dq' = 0", fontsize=9)
    right.plot(loop["t"], loop["tau"], label="tau [N.m]")
    scale = float(np.max(np.abs(loop["tau"])) / np.max(np.abs(loop["dq"])))
    right.plot(loop["t"], loop["dq"] * scale, label=f"dq x {scale:.3g} N.m/rad (scaled to tau's peak)",
               linestyle="--")
    right.set_xlabel("t [s]")
    right.legend(fontsize=8)
    right.set_title("(b) time response to a sinusoidal position", fontsize=9)
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.suptitle(plot_text(f"Fig. 2 - PHD controller force period, {loop['name']}"))
    return save_figure(fig, path)


def step_grid(result: dict, path: Path) -> Path:
    """Fig. 5: step responses of PD and PHD, one row per case, one column per inertia."""
    plt = pyplot()
    cases = list(dict.fromkeys(t["case"] for t in result["traces"]))
    inertias = list(dict.fromkeys(t["inertia"] for t in result["traces"]))
    fig, axes = plt.subplots(len(cases), len(inertias), figsize=(3.6 * len(inertias), 2.6 * len(cases)),
                             squeeze=False)
    rows = {(r["case"], r["controller"], r["inertia"]): r for r in result["step"]}
    for trace in result["traces"]:
        ax = axes[cases.index(trace["case"])][inertias.index(trace["inertia"])]
        row = rows[(trace["case"], trace["controller"], trace["inertia"])]
        ax.plot(*drawable(trace["time"], trace["q"]), color=COLORS[trace["controller"]],
                label=plot_text(f"{trace['controller']} {overshoot_text(row['overshoot_pct'])}"))
        ax.set_title(plot_text(f"{trace['case']}, m = {trace['inertia']:g} kg.m2"), fontsize=9)
        ax.legend(fontsize=8, loc="lower right")
        ax.grid(alpha=0.3)
    _label_grid(axes, "t [s]", "q [rad]")
    fig.suptitle("Fig. 5 - step responses: PHD overshoot stays put as the inertia changes, PD's does not")
    return save_figure(fig, path)


def inertia_invariance(result: dict, path: Path) -> Path:
    """Fig. 6: T.4's two inertias overlaid, each on its own time axis (t / peak time)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    rows = {(r["controller"], r["inertia"]): r for r in result["step"]}
    for ax, controller in zip(axes, ("PHD", "PD")):
        for trace, style in zip([t for t in result["traces"] if t["controller"] == controller], ("-", "--")):
            row = rows[(controller, trace["inertia"])]
            ax.plot(*drawable(trace["time"] / row["peak_time_s"], trace["q"]), linestyle=style,
                    color=COLORS[controller],
                    label=f"m = {trace['inertia']:.3g} kg.m2: {row['overshoot_pct']:.1f} %")
        ax.set_xlim(0, 6)
        ax.set_xlabel("t / peak time")
        ax.set_title(plot_text(f"{controller} ({result['step'][0]['case']}, hardware-like plant)"), fontsize=9)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("q [rad]")
    fig.suptitle("Fig. 6 - the same controller on two inertias 5.36x apart, on normalised time axes")
    return save_figure(fig, path)


def bode(result: dict, path: Path) -> Path:
    """Fig. 7: |Z| and arg Z of the model eq. (24) and the three identifications."""
    plt = pyplot()
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    styles = {"model": ("k-", "complex stiffness eq. (24)"),
              "position_input": ("o", "q as input (eq. 20)"),
              "position_input_ideal": ("x", "q as input (ideal eq. 3)"),
              "torque_input": ("-", "torque as input, ideal actuator"),
              "torque_input_hardware": ("-", "torque as input, hardware-like plant")}
    for key, (style, label) in styles.items():
        points = result["frequency"][key]
        w = np.array([p["omega"] for p in points])
        z = np.array([complex(p["re"], p["im"]) for p in points])
        mag.loglog(w, np.abs(z), style, label=label, markersize=4)
        phase.semilogx(w, np.degrees(np.unwrap(np.angle(z))), style, label=label, markersize=4)
    mag.set_ylabel("|Z| [N.m/rad]")
    phase.set_ylabel("arg Z [deg]")
    phase.set_xlabel("omega [rad/s]")
    mag.legend(fontsize=8)
    for ax in (mag, phase):
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Fig. 7 - F.1 impedance Z = external torque / q")
    return save_figure(fig, path)


def figure_names(kind: str, name: str, inertias=()) -> list[str]:
    """The file names figures_for gives the figures of a scenario of this kind and name (a step scenario with two
    distinct `inertias` draws the invariance figure), known before it runs; [] for a kind without figures."""
    if kind == "hysteresis":
        return ["fig1_hysteresis_loops.png", "fig2_phases.png"]
    if kind == "step" and len({float(i) for i in inertias}) == 2:
        return [f"fig6_{_slug(name)}_inertia_invariance.png"]
    if kind == "step":
        return [f"fig5_{_slug(name)}_steps.png"]
    if kind == "frequency":
        return [f"fig7_{_slug(name)}_impedance.png"]
    return []  # stability: its margins are in report.md; the design maps draw the regions (names from results)


def figures_for(result: dict, out: Path) -> list[Path]:
    """Every figure a scenario result has, written into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    kind, name = result["kind"], result["scenario"]
    if kind == "sweep":
        return [design_map(m, out / f"map_{_slug(m['scenario'])}.png") for m in result["maps"] if m["figure"]]
    names = figure_names(kind, name, [t["inertia"] for t in result.get("traces", [])])
    if kind == "hysteresis":
        return [hysteresis_loops(result, out / names[0]), phases(result, out / names[1])]
    if kind == "step" and names[0].startswith("fig6_"):
        return [inertia_invariance(result, out / names[0])]
    if kind == "step":
        return [step_grid(result, out / names[0])]
    if kind == "frequency":
        return [bode(result, out / names[0])]
    return []


SLUG_MAX = 80  # characters of a scenario name in a figure's file name: with the prefix, the suffix and the
# temporary twin's extra (cosim.platform.tool_files) it stays far within a file system's 255-byte name limit


def _slug(name: str) -> str:
    """`name` as a lower-case ASCII slug; one over SLUG_MAX characters is cut and ends in '_' and 8 hex digits of
    the whole slug's sha256, so long names that differ anywhere still give different file names."""
    import hashlib

    slug = "".join(c if c.isascii() and c.isalnum() else "_" for c in name).strip("_").lower()
    if len(slug) <= SLUG_MAX:
        return slug
    return slug[:SLUG_MAX - 9].rstrip("_") + "_" + hashlib.sha256(slug.encode()).hexdigest()[:8]


def figure_key(scenario: dict) -> str | None:
    """The part of the file names figures_for gives a scenario's figures that comes from the scenario: its name as
    a lower-case ASCII slug (`T.1` and `T 1` both `t_1`); the hysteresis figures have fixed names; None: no
    figure (stability)."""
    kind = scenario.get("kind")
    if kind == "stability":
        return None
    return "fig1_hysteresis_loops, fig2_phases" if kind == "hysteresis" else _slug(str(scenario.get("name", "")))


def check_distinct_figures(scenarios) -> None:
    """ValueError (one line, both files) when two of the (scenario, file) pairs would write their figures under
    the same file names in one folder (one would silently replace the other)."""
    seen: dict[str, tuple] = {}
    for scenario, source in scenarios:
        key = figure_key(scenario)
        if key is None:
            continue
        if key in seen:
            other, where = seen[key]
            raise ValueError(f"{source}: scenario {scenario.get('name')!r} and scenario {other.get('name')!r} of "
                             f"{where} would write the same figure files ({key!r}) into one folder; give them "
                             "names that differ in their letters or digits")
        seen[key] = (scenario, source)
