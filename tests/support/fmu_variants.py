"""A copy of an FMU whose modelDescription.xml says something else (the binary unchanged): for refusals by kind or
capability without writing another FMU."""
from __future__ import annotations

import zipfile
from pathlib import Path


def model_description_variant(fmu, folder, old: str, new: str) -> Path:
    """folder/variant<k>_<name>.fmu: `fmu` with `old` (which must occur) replaced by `new` in its model description."""
    folder = Path(folder)
    path = folder / f"variant{len(list(folder.iterdir()))}_{Path(fmu).name}"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(path, "w") as copy:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                assert old.encode() in data, old
                data = data.replace(old.encode(), new.encode())
            copy.writestr(item, data)
    return path
