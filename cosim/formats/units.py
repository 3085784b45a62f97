"""Units of recorded variables, read from the FMUs' model descriptions."""
from __future__ import annotations

from typing import Iterable


def variable_unit(variable) -> str:
    """The unit of an fmpy ScalarVariable ('' when it has none), its own or its declared type's."""
    declared = getattr(variable, "declaredType", None)
    return variable.unit or (getattr(declared, "unit", None) if declared is not None else None) or ""


def units_of(fmus: dict, names: Iterable[str]) -> dict[str, str]:
    """{'comp.var': unit} for the names whose component is in `fmus` (component -> FMU path); time is 's'."""
    from fmpy import read_model_description

    tables: dict[str, dict] = {}
    units = {}
    for name in names:
        if name == "time":
            units[name] = "s"
            continue
        component, _, variable = name.partition(".")
        if component not in fmus:
            continue
        if component not in tables:
            md = read_model_description(str(fmus[component]))
            tables[component] = {v.name: variable_unit(v) for v in md.modelVariables}
        if variable in tables[component]:
            units[name] = tables[component][variable]
    return units
