"""pythonfmu 0.7.0's hazards seen from the host: which FMUs it built, which guard themselves against its double
release after an exception, the instances that may never be called again, and its sys.path insertions."""
from __future__ import annotations

import functools
import os

from cosim.platform.safe_xml import XmlError, parse_xml_file


def drop_repeated_path(folder: str) -> None:
    """Keep one entry of `folder` in sys.path: pythonfmu's fmi2Instantiate inserts it at the front once per
    instance. The first occurrence stays, so the search order is that of one insertion."""
    import sys

    target = os.path.normpath(folder)
    found = [i for i, entry in enumerate(sys.path) if isinstance(entry, str) and os.path.normpath(entry) == target]
    for i in reversed(found[1:]):
        del sys.path[i]


ABANDONED: list = []  # instances that failed fatally and may not be freed: never called, never collected
MARKER = ("VendorAnnotations/Tool[@name='phd-cosim']/SurvivesExceptions")
"""Written into the model description by fmu_src.fmi2_plumbing.survives_exceptions: every FMI entry point of the
slave is guarded, so the instance can be freed after it raised."""


@functools.lru_cache(maxsize=256)  # an extracted folder never changes: parse its description once
def guards_itself(unzipped: str) -> bool:
    """The FMU says (MARKER) that its slave survives its own exceptions."""
    try:
        return parse_xml_file(os.path.join(unzipped, "modelDescription.xml")).find(MARKER) is not None
    except (OSError, XmlError):
        return False


def is_pythonfmu(unzipped: str) -> bool:
    """Built by pythonfmu (its binary reads the slave's module name from resources/slavemodule.txt)."""
    return os.path.isfile(os.path.join(unzipped, "resources", "slavemodule.txt"))
