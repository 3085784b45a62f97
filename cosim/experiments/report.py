"""report.md of `phd-cosim paper`: predicted against simulated overshoot, the stability margins, the impedance
error against eq. (24), the loops' energies, and the figures. One function per section."""
from __future__ import annotations

from collections import defaultdict

from cosim.platform.text_forms import markdown_cell as _c  # a name from a scenario file, as one table cell


def _f(value, digits: int = 2) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _g(value) -> str:
    return "n/a" if value is None else f"{value:g}"


def _gains(gains: list[dict]) -> list[str]:
    lines = ["## Table I: computed gains beside the printed ones", "",
             "| case | PD (k, b) | k_PHD computed (eq. 13) | beta computed (eq. 12) | printed k_PHD | printed beta |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {_c(g['case'])} | ({g['pd_k']:g}, {g['pd_b']:g}) | {g['k_phd']:.2f} | {g['beta']:.4f} | "
              f"{_g(g['printed_k_phd'])} | {_g(g['printed_beta'])} |" for g in gains]
    cases = {g["case"] for g in gains}
    notes = ["T.3's printed beta = 0.98 is eq. (12)'s 0.9822 rounded; the runs use the computed gains."
             if "T.3" in cases else "",
             "T.4's printed gains are used as printed (they match PD (30, 1.83) near 0.174 kg.m2)."
             if "T.4" in cases else ""]
    notes = " ".join(note for note in notes if note)
    return lines + (["", notes, ""] if notes else [""])


def _overshoot(overshoot_pct: float) -> str:
    """A response that never passes its target has no overshoot (not '-0.00')."""
    return "no overshoot" if overshoot_pct <= 0.0 else f"{overshoot_pct:.2f}"


def _peak_time(row: dict) -> str:
    return "n/a (no overshoot)" if row["overshoot_pct"] <= 0.0 else f"{row['peak_time_s']:.3f}"


def _steps(rows: list[dict]) -> list[str]:
    lines = ["## Step responses: predicted against simulated overshoot", "",
             "| case | controller | inertia [kg.m2] | predicted overshoot [%] | simulated [%] | peak time [s] |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {_c(r['case'])} | {_c(r['controller'])} | {r['inertia']:g} | {_f(r['predicted_overshoot_pct'])} | "
              f"{_overshoot(r['overshoot_pct'])} | {_peak_time(r)} |" for r in rows]
    spread = defaultdict(list)
    for r in rows:
        spread[(r["case"], r["controller"])].append(r["overshoot_pct"])
    lines += ["", "Overshoot spread across the inertias (max - min, percentage points):", "",
              "| case | PHD | PD |", "|---|---|---|"]
    for case in dict.fromkeys(r["case"] for r in rows):
        phd, pd = spread[(case, "PHD")], spread[(case, "PD")]
        lines.append(f"| {_c(case)} | {max(phd) - min(phd):.2f} | {max(pd) - min(pd):.2f} |")
    note = ("Predictions: eq. (6) for PHD (independent of the inertia), eq. (11) for PD on that inertia (n/a: "
            "overdamped); an overshoot below 0 counts as none.")
    if any(r["case"] == "T.4" for r in rows):
        note += (" T.4 runs on the hardware-like plant (SEA lag, delay, filter, encoder noise), where eq. (6) no "
                 "longer holds exactly; what matters there is that PHD's overshoot changes less.")
    return lines + ["", note, ""]


def _stability(stability: dict) -> list[str]:
    lines = ["## How much actuator lag T.4 tolerates", "",
             "| controller | lowest SEA bandwidth that settles [Hz] | largest delay that settles [ms] |",
             "|---|---|---|"]
    for name, s in stability.items():
        bw, dl = s["lowest_bandwidth_hz"]["boundary"], s["largest_delay_s"]["boundary"]
        lines.append(f"| {_c(name)} | {_f(bw)} | {_f(None if dl is None else 1e3 * dl)} |")
    return lines + [""]


def _frequency(errors: dict) -> list[str]:
    lines = ["## F.1 impedance against the complex stiffness model eq. (24)", "",
             "| identification | max relative error | median |", "|---|---|---|"]
    lines += [f"| {_c(name)} | {e['max']:.2e} | {e['median']:.2e} |" for name, e in errors.items()]
    return lines + ["", "Position as input with the ideal law eq. (3) reproduces eq. (24) (describing function "
                    "eq. 19); eq. (20)'s delta and nu and torque as input depart from it, as in the paper's Fig. 7.",
                    ""]


def _hysteresis(rows: list[dict]) -> list[str]:
    lines = ["## Hysteresis loops: energy dissipated per period", "",
             "| setting | beta | delta | nu | dissipated [J] |", "|---|---|---|---|---|"]
    lines += [f"| {_c(h['name'])} | {_c(h['beta'])} | {_c(h['delta'])} | {_c(h['nu'])} | "
              f"{h['dissipated_energy_J']:.3f} |"
              for h in rows]
    return lines + [""]


def _sweeps(sweeps: dict) -> list[str]:
    """Each design map: per value of its y axis, the stable range of its x axis for each controller."""
    lines = []
    for name, s in sweeps.items():
        if "axes" not in s:
            continue
        x, y, controllers = s["axes"]["x"], s["axes"]["y"], s["controllers"]
        lines += [f"## Design map: {_c(name)}", "",
                  f"{s['runs']} runs. Stable = the step settles: within {100 * s['settle']['band']:g} % of the "
                  f"target over the last {s['settle']['window']:g} s of the {s['stop_time_s']:g} s run (a loop still "
                  f"ringing then counts as not stable, like a diverging one). "
                  f"Stable range of {_c(x['label'])} at each {_c(y['label'])}:", "",
                  f"| {_c(y['label'])} | " + " | ".join(map(_c, controllers)) + " |",
                  "|---" * (len(controllers) + 1) + "|"]
        for i, row in enumerate(next(iter(controllers.values()))["boundary"]):
            cells = []
            for c in controllers.values():
                b = c["boundary"][i]
                low, high = b[f"lowest_stable_{x['parameter']}"], b[f"highest_stable_{x['parameter']}"]
                cells.append("none" if low is None else f"{low * x['scale']:.3g} to {high * x['scale']:.3g}")
            lines.append(f"| {row[y['parameter']] * y['scale']:.3g} | " + " | ".join(cells) + " |")
        points = [(c, v["operating_point"]) for c, v in controllers.items() if "operating_point" in v]
        if points:
            lines += ["", "At the operating point: " + "; ".join(
                f"{_c(c)} {'stable' if p['stable'] == 1.0 else 'not stable'}, overshoot {_f(p.get('overshoot_pct'))} %"
                for c, p in points) + "."]
        lines.append("")
    return lines


SECTIONS = (("gains", _gains), ("step", _steps), ("stability", _stability), ("frequency_error", _frequency),
            ("hysteresis", _hysteresis), ("sweeps", _sweeps))


def report_markdown(data: dict, figures: list[str], scenarios: list[dict] | None = None) -> str:
    """The report; `scenarios` (name, description, source of each scenario run) for a `phd-cosim run` of chosen
    scenario files, None for the paper's."""
    if scenarios is None:
        lines = ["# phd-cosim: the paper's experiments", "",
                 "Generated by `phd-cosim paper --out DIR` (every number below was simulated through the "
                 f"co-simulation master and the FMUs; this run took {data.get('runtime_s', 0):.1f} s).", ""]
    else:
        lines = ["# phd-cosim: " + ", ".join(_c(s["name"]) for s in scenarios), "",
                 "Generated by `phd-cosim run` from " + ", ".join(f"`{_c(s['source'])}`" for s in scenarios) +
                 f" (every number below was simulated through the co-simulation master and the FMUs; this run took "
                 f"{data.get('runtime_s', 0):.1f} s).", ""]
        lines += [f"- {_c(s['name'])}: {_c(s['description'])}" for s in scenarios if s.get("description")]
        lines += [""] if any(s.get("description") for s in scenarios) else []
    for key, section in SECTIONS:
        if data.get(key):
            lines += section(data[key])
    lines += ["## Figures", ""] + [f"![{name}]({name})" for name in figures] + [""]
    return "\n".join(lines)
