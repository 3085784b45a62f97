"""Names of a package imported on first use (PEP 562): the package's `__getattr__` and `__dir__`, made once here."""
from __future__ import annotations

import importlib
from typing import Callable


def lazy_exports(package: str, exports: dict[str, str], namespace: dict) -> tuple[Callable, Callable]:
    """(__getattr__, __dir__) for `package` (its __name__), whose names in `exports` ({name: module relative to the
    package}) are imported when first asked for and then kept in `namespace` (the package's globals())."""
    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(f".{exports[name]}", package), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(list(namespace) + sorted(exports))

    return __getattr__, __dir__
