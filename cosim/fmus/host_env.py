"""What a host that is not a Python process needs to run the project's FMUs on this machine.

The pythonfmu binary inside each FMU embeds the Python interpreter but does not link libpython: on Linux the host
must preload it (LD_PRELOAD), on Windows python3.dll must be on PATH. The FMUs use only the Python standard library
and the pythonfmu copy they carry, so no PYTHONPATH is needed.
"""
from __future__ import annotations

import os
import sys
import sysconfig
from pathlib import Path


def libpython_path() -> Path:
    """The shared libpython of the running interpreter (e.g. /usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0)."""
    name = sysconfig.get_config_var("INSTSONAME") or f"libpython{sys.version_info.major}.{sys.version_info.minor}.so"
    for folder in (sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LIBPL"), "/usr/lib/x86_64-linux-gnu",
                   "/usr/lib/aarch64-linux-gnu", "/usr/lib"):
        if folder and (Path(folder) / name).is_file():
            return Path(folder) / name
    raise FileNotFoundError(f"{name} was not found: install the shared Python library (Debian: libpython3-dev or "
                            f"libpython{sys.version_info.major}.{sys.version_info.minor}) for this interpreter")


def host_environment() -> dict[str, str]:
    """Environment variables to add for a non-Python FMI host (Linux: LD_PRELOAD; Windows: PATH)."""
    if os.name == "nt":
        return {"PATH": f"{Path(sys.base_prefix)}{os.pathsep}{os.environ.get('PATH', '')}"}
    return {"LD_PRELOAD": str(libpython_path())}
