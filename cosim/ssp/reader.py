"""Read an SSP 1.0 archive into a System: validate the SSD against the SSP 1.0 schema, extract the FMUs into a
folder, apply ParameterBindings (inline or SSV) as start values and ssc:LinearTransformation as gain/offset."""
from __future__ import annotations

import zipfile
from pathlib import Path

from fmpy import read_model_description
from lxml import etree

from ..system import Component, Connection, System
from ..start_values import fmu_variables
from .namespaces import FMU_ANNOTATION, NS, PHD
from .values import (SspError, add_parameters, check_connected_inputs, check_connection, check_structure,
                     declared_connectors, finite_attribute)


SCHEMA_DIR = Path(__import__("fmpy").__file__).parent / "ssp" / "schema"


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(file=str(SCHEMA_DIR / name))


def _parse(archive: zipfile.ZipFile, member: str, schema: str, where: str) -> etree._Element:
    try:
        root = etree.fromstring(archive.read(member))
    except KeyError:
        raise SspError(f"{where}: the archive has no {member}") from None
    except etree.XMLSyntaxError as error:
        raise SspError(f"{where}: {member} is not well-formed XML: {' '.join(str(error).split())}") from None
    checker = _schema(schema)
    if not checker.validate(root):
        first = checker.error_log[0]
        raise SspError(f"{where}: {member} is not valid SSP 1.0 (line {first.line}): {' '.join(first.message.split())}")
    return root


def _check_guid(element, fmu: Path, where: str, name: str) -> None:
    """The FMU's GUID must be the one recorded when the SSP was written (when it was: our annotation)."""
    recorded = element.find(f"ssd:Annotations/ssc:Annotation[@type='{FMU_ANNOTATION}']/{{{PHD}}}Fmu", NS)
    if recorded is None:
        return
    try:
        guid = read_model_description(str(fmu), validate=False).guid
    except Exception as error:  # noqa: BLE001 - any unreadable FMU is reported the same way
        raise SspError(f"{where}: component {name!r}: the FMU's modelDescription.xml cannot be read: "
                       f"{' '.join(str(error).split())}") from None
    if guid != recorded.get("guid"):
        raise SspError(f"{where}: component {name!r}: the FMU's GUID {guid} does not match the GUID "
                       f"{recorded.get('guid')} recorded in the SSP: the FMU was replaced")


def read_ssp(path, fmu_dir) -> System:
    """The System in the SSP at `path`, its FMUs extracted under `fmu_dir` (which must outlive the run)."""
    path, fmu_dir = Path(path), Path(fmu_dir)
    where = str(path)
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as error:
        raise SspError(f"{where}: cannot be read as an SSP (zip) archive: {error}") from None
    with archive:
        root = _parse(archive, "SystemStructure.ssd", "SystemStructureDescription.xsd", where)
        system = root.find("ssd:System", NS)
        ssd = f"{where}: SystemStructure.ssd"
        check_structure(system, ssd)
        components, names, origins = [], set(), {}
        for element in system.findall("ssd:Elements/ssd:Component", NS):
            name, source = element.get("name"), element.get("source")
            if name in names:
                raise SspError(f"{where}: component {name!r} is defined twice")
            names.add(name)
            if source not in archive.namelist():
                raise SspError(f"{where}: component {name!r} refers to {source!r}, which is not in the archive")
            fmu = fmu_dir / name / Path(source).name
            fmu.parent.mkdir(parents=True, exist_ok=True)
            fmu.write_bytes(archive.read(source))
            if not zipfile.is_zipfile(fmu):
                raise SspError(f"{where}: component {name!r}: {source} is not an FMU (not a zip archive)")
            _check_guid(element, fmu, where, name)
            try:
                variables = fmu_variables(fmu)
            except Exception as error:  # noqa: BLE001 - any unreadable FMU is reported the same way
                raise SspError(f"{where}: component {name!r}: the FMU's modelDescription.xml cannot be read: "
                               f"{' '.join(str(error).split())}") from None
            values = {}
            for binding in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                parameter_sets = binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
                if binding.get("source"):
                    parameter_sets.append(_parse(archive, binding.get("source"),
                                                 "SystemStructureParameterValues.xsd", where))
                prefix = binding.get("prefix", "")
                for parameter_set in parameter_sets:
                    member = f"{where}: {binding.get('source')}" if binding.get("source") and \
                        parameter_set is parameter_sets[-1] else ssd
                    add_parameters(values, parameter_set, prefix, variables, name, member, origins)
            components.append(Component(name, fmu, values))
        connections, connectors = [], declared_connectors(system)
        for link in system.findall("ssd:Connections/ssd:Connection", NS):
            start, end = link.get("startElement"), link.get("endElement")
            if start is None or end is None:
                raise SspError(f"{where}: connections to the system's own connectors are not supported "
                               f"({link.get('startConnector')} -> {link.get('endConnector')})")
            for element_name in (start, end):
                if element_name not in names:
                    raise SspError(f"{where}: a connection refers to component {element_name!r}, which is not "
                                   "in the system")
            check_connection(link, connectors, ssd)
            linear = link.find("ssc:LinearTransformation", NS)
            gain = finite_attribute(linear, "factor", 1.0, ssd)
            offset = finite_attribute(linear, "offset", 0.0, ssd)
            connections.append(Connection(f"{start}.{link.get('startConnector')}",
                                          f"{end}.{link.get('endConnector')}", gain, offset))
    check_connected_inputs(connections, origins)
    return System(components=tuple(components), connections=tuple(connections))


def default_experiment(path) -> tuple[float | None, float | None]:
    """(startTime, stopTime) of the SSD's DefaultExperiment, None where absent."""
    with zipfile.ZipFile(path) as archive:
        root = etree.fromstring(archive.read("SystemStructure.ssd"))
    experiment = root.find("ssd:DefaultExperiment", NS)
    return tuple(finite_attribute(experiment, key, None, f"{path}: SystemStructure.ssd DefaultExperiment")
                 for key in ("startTime", "stopTime"))


__all__ = ["SspError", "default_experiment", "read_ssp"]
