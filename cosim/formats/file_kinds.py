"""Which of this project's YAML formats a file is, told from its top-level keys (no file of these formats has a
`kind` but scenario files): so that a search of a folder for scenario files (`phd-cosim check DIR`) passes over the
signals files and system files that live beside them, and refuses everything else it cannot read."""
from __future__ import annotations

from cosim.formats.signals_schema import SignalsFile
from cosim.formats.system_schema import SystemSpec

SIGNALS_FILE, SYSTEM_FILE = "a signals file", "a system file"


def other_file_kind(data) -> str | None:
    """SIGNALS_FILE or SYSTEM_FILE when the YAML mapping `data` is one (no `kind`, only that format's keys, and the
    key that format cannot do without), None otherwise (a scenario file, or a file that is none of them)."""
    if not isinstance(data, dict) or not data or "kind" in data:
        return None
    keys = set(data)
    if "components" in keys and keys <= set(SystemSpec.model_fields):
        return SYSTEM_FILE
    if keys <= set(SignalsFile.model_fields):
        return SIGNALS_FILE
    return None


__all__ = ["SIGNALS_FILE", "SYSTEM_FILE", "other_file_kind"]
