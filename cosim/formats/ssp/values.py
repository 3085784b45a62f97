"""Values and connections of an SSD/SSV checked while they are read: each refusal is one line naming the archive,
the member (SSD or SSV file) and its line, the parameter or connector, the value and what is allowed.

- ssv:Real is an xs:double that must be finite, ssv:Integer an xs:int, ssv:Boolean an xs:boolean ("true", "false",
  "1", "0"), ssv:String any text, ssv:Enumeration the name of an item of the variable's enumeration type; the kind
  must fit the variable (an Integer value may set a Real or an Enumeration, nothing else crosses types);
- the variable must exist, take start values (parameter or input), and lie in its declared min/max;
- a parameter given twice in one parameter set is refused (which one wins would be a guess);
- a connection must name connectors its elements declare; nested systems are refused, not dropped.
"""
from __future__ import annotations

import math

from cosim.master.fmi.variable_types import array_problem, scalar_names
from cosim.master.start_values import StartValueError, coerce_start_value
from cosim.platform.did_you_mean import did_you_mean
from cosim.formats.ssp.namespaces import NS
from cosim.platform.wording import article

XS_BOOLEAN = {"true": True, "1": True, "false": False, "0": False}
KINDS = ("Real", "Integer", "Boolean", "Enumeration", "String", "Binary")
FITS = {"Real": ("Real",), "Integer": ("Integer", "Enumeration", "Real"), "Boolean": ("Boolean",),
        "String": ("String",), "Enumeration": ("Enumeration",)}


class SspError(ValueError):
    """The SSP archive cannot be used; the message names the file and what is wrong."""


def component_name_problem(name) -> str | None:
    """Why `name` cannot name an SSP component (it becomes `component.variable` and an FMI instance name, never a
    path), None when it can: the one rule of the SSP reader and writer."""
    if not name or not name.isprintable() or any(c in name for c in "./\\") or name != name.strip():
        return "it must be non-empty printable text without '.', '/', '\\' or surrounding spaces"
    return None


def _at(where: str, element) -> str:
    line = getattr(element, "sourceline", None)
    return f"{where} (line {line})" if line else where


def _typed(parameter, where: str) -> tuple[str, str, object]:
    """(kind, text, Python value) of an ssv:Parameter."""
    name = parameter.get("name")
    for kind in KINDS:
        typed = parameter.find(f"ssv:{kind}", NS)
        if typed is None:
            continue
        text = (typed.get("value") or "").strip()
        if kind == "Real":
            try:
                value = float(text)
            except ValueError:
                value = None
            if value is None or not math.isfinite(value):
                raise SspError(f"{_at(where, typed)}: parameter {name!r}: Real value {text!r} is not allowed; "
                                    "it must be a finite number")
            return kind, text, value
        if kind == "Integer":
            try:
                return kind, text, int(text)
            except ValueError:
                raise SspError(f"{_at(where, typed)}: parameter {name!r}: Integer value {text!r} is not a "
                                    "whole number") from None
        if kind == "Boolean":
            if text not in XS_BOOLEAN:
                raise SspError(f"{_at(where, typed)}: parameter {name!r}: Boolean value {text!r} is not "
                                    "allowed; use true, false, 1 or 0")
            return kind, text, XS_BOOLEAN[text]
        if kind == "String":
            return kind, typed.get("value") or "", typed.get("value") or ""
        if kind == "Enumeration":
            return kind, text, text  # an item name: resolved against the variable's type in add_parameters
        raise SspError(f"{_at(where, typed)}: parameter {name!r}: {kind} values are not supported; use Real, "
                            "Integer, Boolean, String or Enumeration")
    raise SspError(f"{_at(where, parameter)}: parameter {name!r} has no Real, Integer, Boolean, String or "
                   "Enumeration value")


def add_parameters(values: dict, parameter_set, prefix: str, variables: dict, component: str, where: str,
                   origins: dict | None = None) -> None:
    """Put the parameter set's values into `values` (variable -> value), each checked against the FMU's
    `variables` (name -> fmpy ScalarVariable); `where` names the archive and the member ('loop.ssp: x.ssv');
    `origins` gets 'component.variable' -> where and line, for later messages."""
    seen: set[str] = set()
    for p in parameter_set.findall("ssv:Parameters/ssv:Parameter", NS):
        raw = p.get("name") or ""
        if raw in seen:
            raise SspError(f"{_at(where, p)}: parameter {raw!r} is given twice; give each parameter once")
        seen.add(raw)
        name = raw.removeprefix(prefix)
        kind, text, value = _typed(p, where)
        problem = array_problem(component, name, variables)
        if problem:
            raise SspError(f"{_at(where, p)}: parameter {raw!r}: {problem}")
        if name not in variables:
            raise SspError(f"{_at(where, p)}: parameter {raw!r}: component {component!r} has no variable "
                                f"{name!r}" + did_you_mean(name, scalar_names(variables)))
        v = variables[name]
        if v.type not in FITS[kind]:
            raise SspError(f"{_at(where, p)}: parameter {raw!r}: {article(kind)} value ({text}) cannot set "
                                f"{component}.{name}, which is {article(v.type)}")
        try:  # an Enumeration's item name is read by coerce_start_value, as for --set mode=Auto
            values[name] = coerce_start_value(component, v, value)
        except StartValueError as error:
            raise SspError(f"{_at(where, p)}: {error}") from None
        if origins is not None:
            origins[f"{component}.{name}"] = _at(where, p)


def check_connected_inputs(connections, origins: dict) -> None:
    """A connected input takes its value from the connection: a start value for it is refused where it was given."""
    for c in connections:
        if c.target in origins:
            raise SspError(f"{origins[c.target]}: parameter for {c.target}: the input is connected to "
                                f"{c.source}, so a start value for it would be ignored; remove it")


def declared_connectors(system) -> dict[str, set[str]]:
    """Element name -> the connector names its ssd:Connectors declare."""
    return {element.get("name"): {c.get("name") for c in element.findall("ssd:Connectors/ssd:Connector", NS)}
            for element in system.findall("ssd:Elements/*", NS)}


def check_structure(system, where: str) -> None:
    """Nested systems are refused (rather than silently dropped)."""
    for nested in system.findall("ssd:Elements/ssd:System", NS):
        raise SspError(f"{_at(where, nested)}: nested system {nested.get('name')!r} is not supported; flatten "
                            "it into the top-level system's components")


def check_connection(link, connectors: dict[str, set[str]], where: str) -> None:
    """Both ends name a connector their element declares."""
    for side in ("start", "end"):
        element, connector = link.get(f"{side}Element"), link.get(f"{side}Connector")
        declared = connectors.get(element, set())
        if connector not in declared:
            raise SspError(f"{_at(where, link)}: connection {link.get('startElement')}.{link.get('startConnector')}"
                                f" -> {link.get('endElement')}.{link.get('endConnector')}: component {element!r} "
                                f"declares no connector {connector!r}" + did_you_mean(connector or "", declared))


def finite_attribute(element, key: str, default: float | None, where: str) -> float | None:
    """A finite xs:double attribute (factor, offset, startTime, ...), `default` when absent."""
    text = element.get(key) if element is not None else None
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise SspError(f"{_at(where, element)}: {key} = {text!r} is not allowed; it must be a finite number")
    return value


__all__ = ["SspError", "add_parameters", "check_connected_inputs", "check_connection", "check_structure",
           "component_name_problem", "declared_connectors", "finite_attribute"]
