"""Read an SSP 1.0 archive into a System: validate the SSD against the SSP 1.0 schema, extract the FMUs into a
folder, apply ParameterBindings (inline or SSV) as start values and ssc:LinearTransformation as gain/offset."""
from __future__ import annotations

import zipfile
from pathlib import Path

from fmpy import read_model_description
from lxml import etree

from ..system import Component, Connection, System
from .namespaces import FMU_ANNOTATION, NS, PHD


class SspError(ValueError):
    """The SSP archive cannot be used; the message names the file and what is wrong."""


SCHEMA_DIR = Path(__import__("fmpy").__file__).parent / "ssp" / "schema"


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(file=str(SCHEMA_DIR / name))


def _parse(archive: zipfile.ZipFile, member: str, schema: str, where: str) -> etree._Element:
    try:
        root = etree.fromstring(archive.read(member))
    except KeyError:
        raise SspError(f"{where}: the archive has no {member}") from None
    except etree.XMLSyntaxError as error:
        raise SspError(f"{where}: {member} is not well-formed XML: {error}") from None
    checker = _schema(schema)
    if not checker.validate(root):
        first = checker.error_log[0]
        raise SspError(f"{where}: {member} is not valid SSP 1.0 (line {first.line}): {first.message}")
    return root


def _value(element) -> float | int | bool:
    for kind in ("Real", "Integer", "Boolean", "Enumeration"):
        typed = element.find(f"ssv:{kind}", NS)
        if typed is not None:
            text = typed.get("value")
            return float(text) if kind == "Real" else (text == "true" if kind == "Boolean" else int(text))
    raise SspError(f"parameter {element.get('name')!r} has no Real, Integer or Boolean value")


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
        components, names = [], set()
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
            values = {}
            for binding in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                parameter_sets = binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
                if binding.get("source"):
                    parameter_sets.append(_parse(archive, binding.get("source"),
                                                 "SystemStructureParameterValues.xsd", where))
                prefix = binding.get("prefix", "")
                for parameter_set in parameter_sets:
                    for p in parameter_set.findall("ssv:Parameters/ssv:Parameter", NS):
                        values[p.get("name").removeprefix(prefix)] = _value(p)
            components.append(Component(name, fmu, values))
        connections = []
        for link in system.findall("ssd:Connections/ssd:Connection", NS):
            start, end = link.get("startElement"), link.get("endElement")
            if start is None or end is None:
                raise SspError(f"{where}: connections to the system's own connectors are not supported "
                               f"({link.get('startConnector')} -> {link.get('endConnector')})")
            for element_name in (start, end):
                if element_name not in names:
                    raise SspError(f"{where}: a connection refers to component {element_name!r}, which is not "
                                   "in the system")
            linear = link.find("ssc:LinearTransformation", NS)
            gain = float(linear.get("factor", 1.0)) if linear is not None else 1.0
            offset = float(linear.get("offset", 0.0)) if linear is not None else 0.0
            connections.append(Connection(f"{start}.{link.get('startConnector')}",
                                          f"{end}.{link.get('endConnector')}", gain, offset))
    return System(components=tuple(components), connections=tuple(connections))


def default_experiment(path) -> tuple[float | None, float | None]:
    """(startTime, stopTime) of the SSD's DefaultExperiment, None where absent."""
    with zipfile.ZipFile(path) as archive:
        root = etree.fromstring(archive.read("SystemStructure.ssd"))
    experiment = root.find("ssd:DefaultExperiment", NS)
    get = (lambda key: float(experiment.get(key)) if experiment is not None and experiment.get(key) else None)
    return get("startTime"), get("stopTime")


__all__ = ["SspError", "default_experiment", "read_ssp"]
