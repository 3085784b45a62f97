"""FMU files opened once per process: checked (archive limits, model description, co-simulation, a binary for this
platform), extracted once, and removed at exit."""
from __future__ import annotations

import atexit
import os
import re
import zipfile
from pathlib import Path

import fmpy

from cosim.errors import ConfigurationError
from cosim.platform import instance_pool
from cosim.platform.interrupts import on_hard_stop
from cosim.platform.model_description import ModelDescriptionError, read_model_description
from cosim.platform.safe_zip import ArchiveError, extract_archive, open_archive
from cosim.platform.tool_files import remove_temporary_folder
from cosim.platform.bounded_read import regular_file_problem

C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")  # what FMI 2.0 allows as modelIdentifier (and binary name)
_EXTRACTED: dict[tuple, str] = {}  # (path, size, mtime) -> folder: one copy (and one loaded binary) per FMU file


@atexit.register
def _remove_extracted() -> None:
    for folder in list(_EXTRACTED.values()):
        remove_temporary_folder(folder)  # and its lock file (cosim.platform.tool_files)


on_hard_stop(_remove_extracted)
atexit.register(instance_pool.free_pooled_instances)  # runs before _remove_extracted (last registered, first run)


SUPPORTED = ("this master runs FMI 2.0 co-simulation and model-exchange FMUs, FMI 3.0 co-simulation FMUs "
             "(no clocks, periodic or triggered input clocks, triggered output clocks) and FMI 3.0 model-exchange "
             "FMUs without clocks")
CLOCKED = ("this master activates periodic input clocks (constant, fixed or tunable) at their ticks and triggered "
           "input clocks from connected triggered output clocks; countdown and changing clocks are refused")
PERIODIC = ("constant", "fixed", "tunable")  # the input clocks' intervalVariability the master activates


def clock_problem(md) -> str | None:
    """Why the master cannot run md's clocks (None: periodic or triggered input clocks, triggered output clocks)."""
    for v in md.modelVariables:
        if v.type != "Clock":
            continue
        if v.causality == "output" and v.intervalVariability != "triggered":
            return f"clock {v.name} is a {v.intervalVariability} output clock"
        if v.causality not in ("input", "output"):
            return f"clock {v.name} is a {v.causality} clock"
        if v.causality == "input" and v.intervalVariability not in (*PERIODIC, "triggered"):
            return f"clock {v.name} is a {v.intervalVariability} input clock"
    return None


def model_exchange_problem(md) -> str | None:
    """What md's FMI 3.0 ModelExchange interface is when the master cannot integrate it (a clock), else None."""
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:
        return (f"an FMI 3.0 model-exchange FMU with the clock {clocks[0]} (this master integrates FMI 3.0 model "
                "exchange without clocks)")
    return None


def unsupported_kind(md) -> str | None:
    """What an FMU whose model description is `md` is, when the master has no adapter for it ("an FMI 3.0
    scheduled-execution FMU", "an FMI 1.0 co-simulation FMU", "an FMI 2.0 no-interface FMU", a clocked FMI 3.0 one);
    None for FMI 2.0 co-simulation or model exchange (cosim.master.fmi.fmi2_me integrates the latter), FMI 3.0
    co-simulation without clocks (cosim.master.fmi.fmi3_cs) or with periodic input clocks only (fmi3_clocks) and FMI
    3.0 model exchange without clocks (fmi3_me; an FMU with both interfaces runs co-simulation unless asked)."""
    version = str(md.fmiVersion)
    parts = (("co-simulation", md.coSimulation), ("model-exchange", md.modelExchange),
             ("scheduled-execution", getattr(md, "scheduledExecution", None)))
    kind = " and ".join(name for name, part in parts if part is not None) or "no-interface"
    if version == "3.0":
        if md.coSimulation is None and md.modelExchange is None:
            return f"an FMI 3.0 {kind} FMU (FMI 3.0 runs as co-simulation or model exchange)"
        if md.coSimulation is None:
            return model_exchange_problem(md)
        problem = clock_problem(md)
        if problem:
            return f"an FMI 3.0 co-simulation FMU whose {problem}; {CLOCKED}"
        return None
    if version != "2.0":
        return f"an FMI {version} {kind} FMU"
    if md.coSimulation is None and md.modelExchange is None:
        return "an FMI 2.0 FMU with neither a co-simulation nor a model-exchange interface"
    return None


def binary_platform(md) -> str:
    """The folder under binaries/ that holds this platform's binary: FMI 2.0 linux64, FMI 3.0 x86_64-linux."""
    return fmpy.platform_tuple if str(md.fmiVersion) == "3.0" else fmpy.platform


_OPENED: dict[tuple, tuple] = {}  # file identity -> (model description, folder): a sweep's runs check and parse once


def open_fmu(name: str, fmu_path) -> tuple:
    """(model description, extracted folder) of an FMU file, checked to be an FMI 2.0 co-simulation or
    model-exchange FMU, an FMI 3.0 co-simulation FMU (clocks as files.clock_problem allows) or an FMI 3.0
    model-exchange FMU (no clocks), with a binary for this
    platform (for each interface it declares); ConfigurationError names
    the component and what is wrong. A file opened before and unchanged
    since (same path, inode, size, mtime and ctime) is not checked and parsed again."""
    path = Path(fmu_path)
    try:
        info = os.stat(path)
        identity = (os.path.realpath(path), info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns)
    except OSError:
        identity = None
    if identity in _OPENED and os.path.isdir(_OPENED[identity][1]):
        return _OPENED[identity]
    opened = _open_fmu(name, path)
    if identity is not None:
        _OPENED[identity] = opened
    return opened


def _open_fmu(name: str, path: Path) -> tuple:
    problem = regular_file_problem(path)  # a folder, /dev/null or a link to a device is said to be one
    if problem:
        raise ConfigurationError(f"component {name!r}: FMU {path} {problem}")
    if not zipfile.is_zipfile(path):
        raise ConfigurationError(f"component {name!r}: {path} is not an FMU (not a zip archive)")
    try:
        md = read_model_description(path)  # archive and XML limits checked before fmpy reads a byte of it
    except ModelDescriptionError as error:
        raise ConfigurationError(f"component {name!r}: {error}") from None
    unsupported = unsupported_kind(md)
    if unsupported:  # before the binary: an unsupported kind is named, not its missing binary
        raise ConfigurationError(f"component {name!r}: {path.name} is {unsupported}; {SUPPORTED}")
    parts = (md.coSimulation, md.modelExchange)
    identifiers = list(dict.fromkeys(part.modelIdentifier for part in parts if part is not None))
    platform = binary_platform(md)
    for identifier in identifiers:
        if not isinstance(identifier, str) or not C_IDENTIFIER.fullmatch(identifier):
            # fmpy would load binaries/<platform>/<identifier>: an absolute path or '..' leaves the archive
            raise ConfigurationError(f"component {name!r}: {path.name}: modelIdentifier {identifier!r} is not "
                                     f"allowed; FMI {md.fmiVersion} requires a C identifier (letters, digits, '_'; "
                                     "no path)")
    try:
        with open_archive(path) as archive:
            members = archive.namelist()
    except ArchiveError as error:  # the file changed since its description was read
        raise ConfigurationError(f"component {name!r}: {error}") from None
    platforms = sorted({n.split("/")[1] for n in members
                        if n.startswith("binaries/") and n.count("/") >= 2 and not n.endswith("/")})
    if platform not in platforms:
        raise ConfigurationError(f"component {name!r}: {path.name} has no binary for {platform} (it has: "
                                 f"{', '.join(platforms) or 'none'})")
    for identifier in identifiers:
        binary = f"binaries/{platform}/{identifier}{fmpy.sharedLibraryExtension}"
        if binary not in members:
            present = sorted(n.split("/", 2)[2] for n in members
                             if n.startswith(f"binaries/{platform}/") and not n.endswith("/"))
            raise ConfigurationError(f"component {name!r}: {path.name} has no {binary}, the binary its "
                                     f"modelIdentifier {identifier!r} names (in binaries/{platform}: "
                                     f"{', '.join(present)})")
    stat = path.stat()
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    if key not in _EXTRACTED or not os.path.isdir(_EXTRACTED[key]):
        try:
            _EXTRACTED[key] = extract_archive(path)
        except ArchiveError as error:  # the file changed since it was checked
            raise ConfigurationError(f"component {name!r}: {error}") from None
    return md, _EXTRACTED[key]
