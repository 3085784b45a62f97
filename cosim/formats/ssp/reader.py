"""Read an SSP 1.0 archive into a System: validate the SSD against the SSP 1.0 schema, extract the FMUs into a
folder, apply ParameterBindings (inline or SSV) as start values and ssc:LinearTransformation as gain/offset.

The archive is untrusted: its limits and member names are checked first (cosim.platform.safe_zip), every FMU member is
extracted once into a folder named by its index (never by a name from the file), and `source` attributes only
reach members of the archive. The XML parser loads no DTD and resolves no external entity."""
from __future__ import annotations

import re
import shutil
import tempfile
import zipfile
from pathlib import Path

from lxml import etree

from cosim.platform.model_description import read_model_description
from cosim.platform.safe_xml import XmlError, parse_xml
from cosim.platform.safe_zip import (ArchiveError, check_archive_file, extract_member, member_name,
                                     open_archive, read_member)
from cosim.master.system import Component, Connection, System
from cosim.master.start_values import fmu_variables
from cosim.formats.ssp.namespaces import FMU_ANNOTATION, NS, PHD
from cosim.formats.ssp.values import (SspError, add_parameters, check_connected_inputs, check_connection,
                                      check_structure, component_name_problem, declared_connectors,
                                      finite_attribute)


SCHEMA_DIR = Path(__import__("fmpy").__file__).parent / "ssp" / "schema"


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(file=str(SCHEMA_DIR / name))


def _parse(archive: zipfile.ZipFile, member: str, schema: str, where: str) -> etree._Element:
    try:  # no DTD, no entity, no network, bounded size, element count and depth (cosim.platform.safe_xml)
        root = parse_xml(read_member(archive, member, where), f"{where}: {member}")
    except (ArchiveError, XmlError) as error:
        raise SspError(str(error)) from None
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
        guid = read_model_description(fmu, validate=False).guid
    except ValueError as error:
        raise SspError(f"{where}: component {name!r}: the FMU's modelDescription.xml cannot be read: "
                       f"{' '.join(str(error).split())}") from None
    if guid != recorded.get("guid"):
        raise SspError(f"{where}: component {name!r}: the FMU's GUID {guid} does not match the GUID "
                       f"{recorded.get('guid')} recorded in the SSP: the FMU was replaced")


def _check_component_name(name, where: str) -> None:
    """Names become `component.variable` and FMI instance names, never paths; refuse what could be mistaken."""
    problem = component_name_problem(name)
    if problem:
        raise SspError(f"{where}: component name {name!r} is not allowed: {problem}")


_PLAIN_FILE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,100}$")


def _extract_fmu(archive: zipfile.ZipFile, member: str, folder: Path, where: str) -> Path:
    """Member `member` (an FMU) as a new file in the new folder `folder`, checked to be an FMU within the limits."""
    folder.mkdir()
    base = member.rsplit("/", 1)[-1]
    fmu = folder / (base if _PLAIN_FILE_NAME.match(base) else "model.fmu")
    extract_member(archive, member, fmu, where)
    if not zipfile.is_zipfile(fmu):
        raise SspError(f"{where}: {member} is not an FMU (not a zip archive)")
    # An FMU is an archive of its own: a bomb, a lying header or a bad CRC inside the SSP is refused here, by name.
    check_archive_file(fmu, where=f"{where}: {member}", inflate=True)
    return fmu


def read_ssp(path, fmu_dir) -> System:
    """The System in the SSP at `path`, its FMUs extracted under `fmu_dir` (which must outlive the run) as
    `fmu_dir/ssp-<random>/fmu<i>/<file>.fmu`, one copy per archive member however many components use it."""
    path, fmu_dir = Path(path), Path(fmu_dir)
    where = str(path)
    try:
        with open_archive(path, where) as archive:
            fmu_dir.mkdir(parents=True, exist_ok=True)
            folder = Path(tempfile.mkdtemp(prefix="ssp-", dir=fmu_dir))  # a new folder per read: nothing shares it
            try:
                return _read_system(archive, folder, where)
            except BaseException:
                shutil.rmtree(folder, ignore_errors=True)  # a refused SSP leaves nothing extracted behind
                raise
    except ArchiveError as error:
        raise SspError(str(error).replace("as a zip archive", "as an SSP (zip) archive")) from None


def _read_system(archive: zipfile.ZipFile, fmu_dir: Path, where: str) -> System:
    members = archive.namelist()
    root = _parse(archive, "SystemStructure.ssd", "SystemStructureDescription.xsd", where)
    system = root.find("ssd:System", NS)
    ssd = f"{where}: SystemStructure.ssd"
    check_structure(system, ssd)
    components, names, origins = [], set(), {}
    extracted: dict[str, Path] = {}  # archive member -> its one extracted copy
    for element in system.findall("ssd:Elements/ssd:Component", NS):
        name, source = element.get("name"), element.get("source")
        _check_component_name(name, where)
        if name in names:
            raise SspError(f"{where}: component {name!r} is defined twice")
        names.add(name)
        member = member_name(source, members, where, f"component {name!r}: source")
        if member not in extracted:
            extracted[member] = _extract_fmu(archive, member, fmu_dir / f"fmu{len(extracted)}", where)
        fmu = extracted[member]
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
                ssv = member_name(binding.get("source"), members, where,
                                  f"component {name!r}: ParameterBinding source")
                parameter_sets.append(_parse(archive, ssv, "SystemStructureParameterValues.xsd", where))
            prefix = binding.get("prefix", "")
            for parameter_set in parameter_sets:
                member = f"{where}: {ssv}" if binding.get("source") and parameter_set is parameter_sets[-1] else ssd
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
    try:
        with open_archive(path) as archive:
            root = parse_xml(read_member(archive, "SystemStructure.ssd", str(path)), f"{path}: SystemStructure.ssd")
    except (ArchiveError, XmlError) as error:
        raise SspError(str(error)) from None
    experiment = root.find("ssd:DefaultExperiment", NS)
    return tuple(finite_attribute(experiment, key, None, f"{path}: SystemStructure.ssd DefaultExperiment")
                 for key in ("startTime", "stopTime"))


__all__ = ["SspError", "default_experiment", "read_ssp"]
