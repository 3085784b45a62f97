"""What an FMU, an SSP or a system file contains, as plain data (for `phd-cosim info`)."""
from __future__ import annotations

from pathlib import Path

from cosim.platform.model_description import read_model_description
from cosim.platform.safe_zip import open_archive
from cosim.platform.text_forms import display_width, shown

CAPABILITIES = ("canGetAndSetFMUstate", "canSerializeFMUstate", "canHandleVariableCommunicationStepSize",
                "canInterpolateInputs", "providesDirectionalDerivative", "needsExecutionTool",
                "canBeInstantiatedOnlyOncePerProcess")
# FMI 3.0 co-simulation's own (fmpy spells canGetAndSetFMUState and canSerializeFMUState as FMI 2.0 does)
CAPABILITIES3 = CAPABILITIES[:4] + ("hasEventMode", "providesEvaluateDiscreteStates", "mightReturnEarlyFromDoStep",
                                    "canReturnEarlyAfterIntermediateUpdate", "providesIntermediateUpdate",
                                    "needsExecutionTool", "canBeInstantiatedOnlyOncePerProcess")
CLOCK_ATTRIBUTES = ("intervalVariability", "intervalDecimal", "shiftDecimal", "supportsFraction", "resolution",
                    "intervalCounter", "shiftCounter", "priority", "canBeDeactivated")


def _typed(text, kind: str):
    """A model description's attribute text as a number or bool of the variable's type; None stays None."""
    if text is None:
        return None
    if kind in ("Real", "Float64", "Float32"):
        return float(text)
    if kind in ("Integer", "Enumeration") or kind.startswith(("Int", "UInt")):
        return int(text)
    if kind == "Boolean":
        return str(text).lower() in ("true", "1")
    return str(text)


def _attribute(variable, name: str):
    """The variable's own attribute, else its declared type's (unit, min, max)."""
    own = getattr(variable, name, None)
    declared = getattr(variable, "declaredType", None)
    return own if own is not None or declared is None else getattr(declared, name, None)


def platforms(fmu) -> list[str]:
    """Binary platforms in the archive (binaries/<platform>/...), plus 'sources' when it ships C sources."""
    with open_archive(fmu) as archive:  # limits checked: info reads what simulate would refuse no further
        names = archive.namelist()
    found = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2
                    and not n.endswith("/")})
    return found + (["sources"] if any(n.startswith("sources/") and not n.endswith("/") for n in names) else [])


def fmu_info(path) -> dict:
    """FMI version, model identifier, GUID, platforms, capabilities, default experiment and every variable."""
    path = Path(path)
    md = read_model_description(path)  # ModelDescriptionError (a ValueError) names the file and the problem
    cs = md.coSimulation
    experiment = md.defaultExperiment
    fmi3 = str(md.fmiVersion) == "3.0"
    interfaces = (("CoSimulation", cs), ("ModelExchange", md.modelExchange),
                  ("ScheduledExecution", getattr(md, "scheduledExecution", None)))
    return {
        "file": str(path), "kind": "fmu", "fmiVersion": md.fmiVersion, "modelName": md.modelName,
        "modelIdentifier": cs.modelIdentifier if cs else (md.modelExchange.modelIdentifier if md.modelExchange
                                                          else None),
        "interfaces": [k for k, v in interfaces if v],
        "guid": md.guid, "description": md.description, "generationTool": md.generationTool,
        "platforms": platforms(path),
        "capabilities": {name: bool(getattr(cs, name, False)) for name in (CAPABILITIES3 if fmi3 else CAPABILITIES)}
        if cs else {},
        "clocks": clocks(path, md) if fmi3 else [],
        "defaultExperiment": {key: float(getattr(experiment, key)) if getattr(experiment, key) is not None else None
                              for key in ("startTime", "stopTime", "stepSize", "tolerance")} if experiment else None,
        # as fmpy counts them: FMI 2.0's <ModelStructure><Derivatives>, and the attribute numberOfEventIndicators
        "numberOfContinuousStates": md.numberOfContinuousStates, "numberOfEventIndicators": md.numberOfEventIndicators,
        "variables": [{
            "name": v.name, "valueReference": v.valueReference, "causality": v.causality,
            "variability": v.variability, "initial": v.initial, "type": v.type, "unit": _attribute(v, "unit"),
            "start": _typed(v.start, v.type), "min": _typed(_attribute(v, "min"), v.type),
            "max": _typed(_attribute(v, "max"), v.type), "description": v.description,
        } for v in md.modelVariables],
    }


def clocks(path, md) -> list[dict]:
    """An FMI 3.0 FMU's clocks: name, causality, the attributes of its <Clock> as written (interval, shift, ...)
    and the variables it clocks."""
    from cosim.platform.model_description import model_description_xml
    from cosim.platform.safe_xml import parse_xml

    # fmpy 0.3.32 reads no intervalDecimal: the XML itself, within the archive's and the XML limits
    root = parse_xml(model_description_xml(path), f"{path}: modelDescription.xml")
    written = {e.get("name"): e for e in root.iter("Clock")}
    clocked: dict[str, list[str]] = {}
    for v in md.modelVariables:
        for clock in v.clocks or ():
            clocked.setdefault(clock.name, []).append(v.name)
    return [{"name": name, "causality": e.get("causality"),
             **{k: e.get(k) for k in CLOCK_ATTRIBUTES if e.get(k) is not None},
             "clocks": clocked.get(name, [])} for name, e in written.items()]


def system_info(path, fmu_dir) -> dict:
    """Components (FMU, model, GUID), connections, parameter sets (start values), signals, record, experiment
    of an SSP (with its signals file) or a system file."""
    from cosim.master.signals import signal_to_dict
    from cosim.formats.sources import open_source

    system, experiment, kind, _ = open_source(path, fmu_dir)
    components = []
    for c in system.components:
        md = read_model_description(c.fmu)
        components.append({"name": c.name, "fmu": c.fmu.name, "modelIdentifier": md.coSimulation.modelIdentifier,
                           "guid": md.guid, "fmiVersion": md.fmiVersion, "step_multiple": c.step_multiple})
    return {
        "file": str(path), "kind": kind, "components": components,
        "connections": [{"from": c.source, "to": c.target, "gain": c.gain, "offset": c.offset}
                        for c in system.connections],
        "parameterSets": {c.name: dict(c.start_values) for c in system.components if c.start_values},
        "signals": {target: _plain(signal_to_dict, s) for target, s in system.signals.items()},
        "record": list(system.record),
        "experiment": {k: getattr(experiment, k) for k in experiment.__dataclass_fields__
                       if getattr(experiment, k) is not None and k != "step_rule"},
    }


def _plain(to_dict, signal) -> dict:
    try:
        return to_dict(signal)
    except ValueError:
        return {"kind": "callable"}


def fmi_text(value) -> str:
    """A value as a model description spells it: Booleans true/false, Reals in the shortest %g form, None empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


COLUMN_MAX = 60  # display columns a padded column may take; a longer cell is on its own line, cut in the row


def columns(header: list[str], rows: list[list[str]], right: set[int] = frozenset(), indent: str = "  ") -> list[str]:
    """Header and rows as lines of columns each as wide as its widest cell in terminal columns, at most COLUMN_MAX
    (wide names widen their column, the others stay aligned); a cell wider than that is written whole on a line of
    its own above its row (after its header's name, except in the first column) and cut to the column with '…' in
    the row, so one long name never pads every row. Columns whose index is in `right` are right-aligned; the last
    column is left as it is. Control characters in cells are shown escaped."""
    table = [[shown(cell) for cell in r] for r in [header, *rows]]
    widths = [max([display_width(r[i]) for r in table if display_width(r[i]) <= COLUMN_MAX] or [1])
              for i in range(len(header) - 1)]

    def line(cells: list[str]) -> list[str]:
        whole = [(i, cell) for i, cell in enumerate(cells[:-1]) if display_width(cell) > widths[i]]
        cells = [_cut(cell, widths[i]) if display_width(cell) > widths[i] else cell for i, cell in
                 enumerate(cells[:-1])] + cells[-1:]
        parts = [" " * (w - display_width(cell)) + cell if i in right else cell + " " * (w - display_width(cell))
                 for i, (cell, w) in enumerate(zip(cells, widths))]
        above = [indent + (cell if i == 0 else f"{table[0][i]} {cell}") for i, cell in whole]
        return above + [(indent + " ".join(parts) + "  " + cells[-1]).rstrip()]

    return [text for r in table for text in line(r)]


def _cut(text: str, width: int) -> str:
    """`text` cut to `width` display columns, its last one '…'."""
    kept, used = [], 0
    for c in text:
        w = display_width(c)
        if used + w > width - 1:
            break
        kept.append(c)
        used += w
    return "".join(kept) + "…"


def format_fmu(info: dict) -> str:
    """The text `phd-cosim info X.fmu` prints."""
    experiment = info["defaultExperiment"] or {}
    lines = [f"{info['file']}: FMI {info['fmiVersion']} {', '.join(info['interfaces'])}",
             f"  model        {info['modelName']} (identifier {info['modelIdentifier']})",
             f"  GUID         {info['guid']}",
             f"  generated by {info['generationTool'] or 'unknown'}",
             f"  platforms    {', '.join(info['platforms']) or 'none'}",
             f"  capabilities {', '.join(k for k, v in info['capabilities'].items() if v) or 'none'}",
             "  experiment   " + (", ".join(f"{k} = {v:g}" for k, v in experiment.items() if v is not None)
                                  or "none"),
             *[f"  clock        {c['name']} ({c['causality']}; "
               + ", ".join(f"{k} = {c[k]}" for k in CLOCK_ATTRIBUTES if k in c)
               + f"), clocks {', '.join(c['clocks']) or 'no variable'}" for c in info.get("clocks", [])],
             f"  continuous states {info['numberOfContinuousStates']}, event indicators "
             f"{info['numberOfEventIndicators']}, variables {len(info['variables'])}",
             f"  description  {info['description'] or ''}", ""]
    header = ["variable", "vr", "causality", "variability", "type", "unit", "start", "min", "max", "description"]
    rows = [[v["name"], str(v["valueReference"]), v["causality"] or "", v["variability"] or "", v["type"],
             v["unit"] or "", fmi_text(v["start"]), fmi_text(v["min"]), fmi_text(v["max"]), v["description"] or ""]
            for v in info["variables"]]
    return "\n".join(map(shown, lines + columns(header, rows, right={1, 6, 7, 8})))  # names and texts escaped


def format_system(info: dict) -> str:
    """The text `phd-cosim info X.ssp|system.yaml` prints."""
    lines = [f"{info['file']}: {'SSP' if info['kind'] == 'ssp' else 'system file'} with "
             f"{len(info['components'])} components", "  components"]
    width = max([12] + [display_width(shown(c["name"])) for c in info["components"]
                        if display_width(shown(c["name"])) <= COLUMN_MAX])  # one long name pads no other
    padded = {c["name"]: shown(c["name"]) + " " * max(0, width - display_width(shown(c["name"])))
              for c in info["components"]}
    lines += [f"    {padded[c['name']]} {c['fmu']} ({c['modelIdentifier']}, FMI {c['fmiVersion']}, GUID {c['guid']})"
              + (f", every {c['step_multiple']} steps" if c["step_multiple"] != 1 else "")
              for c in info["components"]]
    lines.append("  connections")
    lines += [f"    {c['from']} -> {c['to']}" + (f" (gain {c['gain']:g}, offset {c['offset']:g})"
                                                 if (c["gain"], c["offset"]) != (1.0, 0.0) else "")
              for c in info["connections"]] or ["    none"]
    lines.append("  parameter sets (start values)")
    lines += [f"    {name}: " + ", ".join(f"{k} = {fmi_text(v)}" for k, v in values.items())
              for name, values in info["parameterSets"].items()] or ["    none"]
    lines.append("  signals")
    lines += [f"    {target}: " + ", ".join(f"{k} = {fmi_text(v) if isinstance(v, bool) else v}"
                                        for k, v in spec.items())
              for target, spec in info["signals"].items()] or ["    none"]
    lines.append(f"  record       {', '.join(info['record']) or 'every output'}")
    lines.append("  experiment   " + (", ".join(f"{k} = {v}" for k, v in info["experiment"].items()) or "none"))
    return "\n".join(map(shown, lines))  # every name and value from the file escaped for the terminal
