"""Write a System as an SSP 1.0 archive: SystemStructure.ssd, the FMUs under resources/, one SSV per component
with its start values (parameters and inputs), connections with ssc:LinearTransformation when gain/offset apply.

Every SSV holds a ParameterSet named PARAMETER_SET, so that tools which apply parameter sets by name (ecos:
`--parameterSet initialValues`) apply all components' values at once."""
from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, register_namespace, tostring

from fmpy import read_model_description

from cosim.platform.tool_files import output_file
from cosim.master.system import System, split_name
from cosim.formats.ssp.namespaces import FMU_ANNOTATION, PHD, SSC, SSD, SSV

for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("phd", PHD)):
    register_namespace(_prefix, _uri)

PARAMETER_SET = "initialValues"
TYPES = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean"}


def write_ssp(system: System, path, name: str = "system", start_time: float = 0.0,
              stop_time: float | None = None) -> Path:
    """Write `system` to `path` (.ssp) atomically (cosim.platform.tool_files) and return the path."""
    path = Path(path)
    resources: dict[Path, str] = {}  # FMU file -> archive name, one copy per distinct file
    root = Element(f"{{{SSD}}}SystemStructureDescription", version="1.0", name=name)
    ssd_system = SubElement(root, f"{{{SSD}}}System", name=name)
    elements = SubElement(ssd_system, f"{{{SSD}}}Elements")
    parameter_sets = {}
    for component in system.components:
        fmu = component.fmu.resolve()
        if fmu not in resources:
            resources[fmu] = f"resources/{fmu.stem}_{len(resources)}.fmu" if fmu.stem in \
                {Path(r).stem for r in resources.values()} else f"resources/{fmu.name}"
        md = read_model_description(str(fmu))
        element = SubElement(elements, f"{{{SSD}}}Component", name=component.name, source=resources[fmu],
                             type="application/x-fmu-sharedlibrary")
        connectors = SubElement(element, f"{{{SSD}}}Connectors")
        variables = {v.name: v for v in md.modelVariables}
        for v in md.modelVariables:
            if v.causality in ("input", "output", "parameter") and v.type in TYPES:
                connector = SubElement(connectors, f"{{{SSD}}}Connector", name=v.name, kind=v.causality)
                SubElement(connector, f"{{{SSC}}}{TYPES[v.type]}")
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


def _parameter_set(name: str, values: dict, variables: dict) -> Element:
    root = Element(f"{{{SSV}}}ParameterSet", version="1.0", name=PARAMETER_SET)
    parameters = SubElement(root, f"{{{SSV}}}Parameters")
    for variable, value in values.items():
        if variable not in variables:
            raise ValueError(f"component {name}: start value for unknown variable {variable!r}")
        kind = TYPES.get(variables[variable].type)
        if kind is None:
            raise ValueError(f"component {name}: {variable} is a {variables[variable].type}; SSV values here are "
                             "numbers only")
        text = repr(float(value)) if kind == "Real" else (str(bool(value)).lower() if kind == "Boolean"
                                                          else str(int(value)))
        parameter = SubElement(parameters, f"{{{SSV}}}Parameter", name=variable)
        SubElement(parameter, f"{{{SSV}}}{kind}", value=text)
    return root


def _xml(element: Element) -> bytes:
    """Indented, one element a line, so that a hand-edited file's XML errors point at a meaningful line."""
    indent(element, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(element, encoding="utf-8")
