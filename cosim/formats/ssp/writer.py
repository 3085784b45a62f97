"""Write a System as an SSP 1.0 archive: SystemStructure.ssd, the FMUs under resources/, one SSV per component
with its start values (parameters and inputs), connections with ssc:LinearTransformation when gain/offset apply.

Connectors are declared only for the variables in use: the ends of connections and the variables given a value.
Each connector's type is spelled as SSP 1.0 does (ssc:Real, ssc:Integer, ssc:Boolean, ssc:String, ssc:Enumeration
naming an entry of the SSD's ssd:Enumerations; an FMI 3.0 Clock: no type element, the FMU says what it is); SSV
values likewise (an Enumeration by its item name).
Every SSV holds a ParameterSet named PARAMETER_SET, so that tools which apply parameter sets by name (ecos:
`--parameterSet initialValues`) apply all components' values at once."""
from __future__ import annotations

import math
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, register_namespace, tostring


from cosim.platform.model_description import read_model_description
from cosim.platform.text_forms import xml_problem
from cosim.platform.tool_files import output_file
from cosim.master.system import System, split_name
from cosim.master.start_values import coerce_start_value
from cosim.formats.ssp.namespaces import FMU_ANNOTATION, PHD, SSC, SSD, SSV
from cosim.formats.ssp.values import component_name_problem
from cosim.master.fmi.variable_types import loop_variables

for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("phd", PHD)):
    register_namespace(_prefix, _uri)

PARAMETER_SET = "initialValues"
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")  # FMI 2.0 types, spelled the same in SSP 1.0
CONNECTOR_KINDS = ("input", "output", "parameter", "calculatedParameter")  # FMI causalities SSP 1.0 names alike


def write_ssp(system: System, path, name: str = "system", start_time: float = 0.0,
              stop_time: float | None = None) -> Path:
    """Write `system` to `path` (.ssp) atomically (cosim.platform.tool_files) and return the path; what the SSP
    reader would refuse (see check_writable) is refused first, in one line, and nothing is written."""
    path = Path(path)
    check_writable(system, name, start_time, stop_time)
    resources: dict[Path, str] = {}  # FMU file -> archive name, one copy per distinct file
    stems: set[str] = set()  # the archive names' stems so far
    root = Element(f"{{{SSD}}}SystemStructureDescription", version="1.0", name=name)
    ssd_system = SubElement(root, f"{{{SSD}}}System", name=name)
    elements = SubElement(ssd_system, f"{{{SSD}}}Elements")
    parameter_sets, enumerations = {}, {}
    for component in system.components:
        fmu = component.fmu.resolve()
        if fmu not in resources:  # `stems`: one set, not one per component
            resources[fmu] = f"resources/{fmu.stem}_{len(resources)}.fmu" if fmu.stem in stems else \
                f"resources/{fmu.name}"
            stems.add(Path(resources[fmu]).stem)
        md = read_model_description(fmu)
        element = SubElement(elements, f"{{{SSD}}}Component", name=component.name, source=resources[fmu],
                             type="application/x-fmu-sharedlibrary")
        variables = {v.name: v for v in loop_variables(md)}
        connectors = SubElement(element, f"{{{SSD}}}Connectors")
        connected = _connected(system, component.name)
        used = connected | set(component.start_values)
        for v in loop_variables(md):
            if v.name in used:
                _connector(connectors, component.name, v, v.name in connected, enumerations)
        if len(connectors) == 0:
            element.remove(connectors)
        if component.start_values:
            source = f"resources/{component.name}.ssv"
            bindings = SubElement(element, f"{{{SSD}}}ParameterBindings")
            SubElement(bindings, f"{{{SSD}}}ParameterBinding", source=source)
            parameter_sets[source] = _parameter_set(component.name, component.start_values, variables)
        annotations = SubElement(element, f"{{{SSD}}}Annotations")  # lets a reader notice a replaced FMU
        annotation = SubElement(annotations, f"{{{SSC}}}Annotation", type=FMU_ANNOTATION)
        SubElement(annotation, f"{{{PHD}}}Fmu", guid=md.guid, modelName=md.modelName)
    connections = SubElement(ssd_system, f"{{{SSD}}}Connections")
    for c in system.connections:
        (sc, sv), (tc, tv) = split_name(c.source), split_name(c.target)
        link = SubElement(connections, f"{{{SSD}}}Connection", startElement=sc, startConnector=sv,
                          endElement=tc, endConnector=tv)
        if c.gain != 1.0 or c.offset != 0.0:
            SubElement(link, f"{{{SSC}}}LinearTransformation", factor=repr(float(c.gain)), offset=repr(float(c.offset)))
    if len(connections) == 0:
        ssd_system.remove(connections)
    if enumerations:
        _enumerations(root, enumerations)
    experiment = {"startTime": repr(float(start_time))}
    if stop_time is not None:
        experiment["stopTime"] = repr(float(stop_time))
    SubElement(root, f"{{{SSD}}}DefaultExperiment", experiment)

    with output_file(path, "wb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", _xml(root))
        for fmu, arcname in resources.items():
            archive.write(fmu, arcname)
        for source, parameter_set in parameter_sets.items():
            archive.writestr(source, _xml(parameter_set))
    return path


def check_writable(system: System, name: str = "system", start_time: float = 0.0,
                   stop_time: float | None = None) -> None:
    """ValueError (one line: the component, the key, the value, what is allowed) for what the SSP reader refuses:
    a component name against its rule (cosim.formats.ssp.values.component_name_problem), text XML 1.0 cannot
    hold (control characters, lone surrogates) in a name or String value, a non-finite Real (start value, gain,
    offset, start or stop time [s]), a start value for an input a connection drives, a component that asks for the
    model-exchange interface of an FMU that has co-simulation too (SSP 1.0 cannot say which interface runs) or for
    Event Mode (Component.event_mode: neither), clock connections in a cycle (cosim.master.event_points: a run of
    the SSP refuses them)."""
    _text("the system name", name)
    for component in system.components:
        problem = component_name_problem(component.name)
        if problem:
            raise ValueError(f"component name {component.name!r} cannot be written to an SSP: {problem}")
        if component.interface == "model-exchange":
            from cosim.master.fmi.files import open_fmu

            if open_fmu(component.name, component.fmu)[0].coSimulation is not None:
                raise ValueError(f"component {component.name}: interface = 'model-exchange' cannot be written to an "
                                 "SSP: SSP 1.0 does not say which interface of an FMU runs, and its readers take "
                                 "co-simulation where the FMU has it; run the system file itself")
        if component.event_mode:
            raise ValueError(f"component {component.name}: event_mode = true cannot be written to an SSP: SSP 1.0 "
                             "has no word for running an FMU without clocks in Event Mode; run the system file itself")
        for variable, value in component.start_values.items():
            _text(f"component {component.name}: start value name", variable)
            if isinstance(value, str):
                _text(f"component {component.name}: start value of {variable}", value)
            elif isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"component {component.name}: start value of {variable} = {value!r} cannot be "
                                 "written to an SSP: a Real there must be a finite number")
    driven = {c.target for c in system.connections}
    for component in system.components:
        for variable in component.start_values:
            if f"{component.name}.{variable}" in driven:
                raise ValueError(f"component {component.name}: start value of {variable}: the input is driven by a "
                                 "connection; an SSP cannot give it a start value (remove one of the two)")
    for c in system.connections:
        for key, value in (("gain", c.gain), ("offset", c.offset)):
            if not math.isfinite(float(value)):
                raise ValueError(f"connection {c.source} -> {c.target}: {key} = {value!r} cannot be written to an "
                                 "SSP: it must be a finite number")
    for key, value in (("start time", start_time), ("stop time", stop_time)):
        if value is not None and not math.isfinite(float(value)):
            raise ValueError(f"{key} = {value!r} cannot be written to an SSP: it must be a finite number of seconds")
    from cosim.master.event_points import system_clock_cycle

    cycle = system_clock_cycle(system)
    if cycle:
        raise ValueError(f"{cycle}; such a system cannot be written to an SSP (its run would be refused)")


def _text(what: str, text) -> None:
    problem = xml_problem(text)
    if problem:
        raise ValueError(f"{what} {text!r} cannot be written to an SSP: XML 1.0 cannot hold its {problem} (control "
                         "characters and lone surrogates are not allowed)")


def _connected(system: System, component: str) -> set[str]:
    """The component's variables that are an end of a connection."""
    ends = {split_name(name) for c in system.connections for name in (c.source, c.target)}
    return {variable for owner, variable in ends if owner == component}


def _connector(connectors: Element, component: str, v, connected: bool, enumerations: dict) -> None:
    """One ssd:Connector for FMU variable `v`; an input that is given a value but not connected is, for the
    system, a parameter (an SSP tool sets it once, and does not look for the connection that feeds it). An FMI 3.0
    Clock has no SSP 1.0 type: its connector has no type element (SSP 1.0 allows none; the FMU says what it is)."""
    if v.type == "Clock" and v.causality in ("input", "output"):
        SubElement(connectors, f"{{{SSD}}}Connector", name=v.name, kind=v.causality)
        return
    if v.type not in TYPES:
        raise ValueError(f"component {component}: {v.name} is of type {v.type}, which SSP 1.0 cannot connect")
    if v.causality not in CONNECTOR_KINDS:
        raise ValueError(f"component {component}: {v.name} is a {v.causality} variable; SSP connectors are inputs, "
                         "outputs and parameters")
    kind = "parameter" if v.causality == "input" and not connected else v.causality
    connector = SubElement(connectors, f"{{{SSD}}}Connector", name=v.name, kind=kind)
    if v.type == "Enumeration":
        declared = v.declaredType
        enumerations[declared.name] = declared
        SubElement(connector, f"{{{SSC}}}Enumeration", name=declared.name)
    else:
        SubElement(connector, f"{{{SSC}}}{v.type}")


def _enumerations(root: Element, enumerations: dict) -> None:
    """ssd:Enumerations after the ssd:System, one ssc:Enumeration per FMI enumeration type used."""
    block = Element(f"{{{SSD}}}Enumerations")
    for name, declared in enumerations.items():
        enumeration = SubElement(block, f"{{{SSC}}}Enumeration", name=name)
        for item in declared.items:
            SubElement(enumeration, f"{{{SSC}}}Item", name=item.name, value=str(int(item.value)))
    root.insert(1, block)


def _parameter_set(name: str, values: dict, variables: dict) -> Element:
    root = Element(f"{{{SSV}}}ParameterSet", version="1.0", name=PARAMETER_SET)
    parameters = SubElement(root, f"{{{SSV}}}Parameters")
    for variable, value in values.items():
        if variable not in variables:
            raise ValueError(f"component {name}: start value for unknown variable {variable!r}")
        v = variables[variable]
        value = coerce_start_value(name, v, value)  # its type's value: an Enumeration item name becomes its number
        attributes = {"value": _value_text(name, v, value)}
        if v.type == "Enumeration":
            attributes["name"] = v.declaredType.name
        elif v.type not in TYPES:
            raise ValueError(f"component {name}: {variable} is of type {v.type}, which SSP 1.0 cannot set")
        parameter = SubElement(parameters, f"{{{SSV}}}Parameter", name=variable)
        SubElement(parameter, f"{{{SSV}}}{v.type}", attributes)
    return root


def _value_text(component: str, v, value) -> str:
    """The SSV text of `value` for variable `v`: xs:double, xs:int, xs:boolean, the text, or the item name."""
    if v.type == "Real":
        return repr(float(value))
    if v.type == "Boolean":
        return str(bool(value)).lower()
    if v.type == "String":
        return str(value)
    if v.type == "Enumeration":
        names = {int(item.value): item.name for item in v.declaredType.items}
        if int(value) not in names:
            raise ValueError(f"component {component}: {v.name} = {value!r} is no item of enumeration "
                             f"{v.declaredType.name} (items {names})")
        return names[int(value)]
    return str(int(value))


def _xml(element: Element) -> bytes:
    """Indented, one element a line, so that a hand-edited file's XML errors point at a meaningful line."""
    indent(element, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(element, encoding="utf-8")
