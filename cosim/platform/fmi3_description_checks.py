"""What an FMI 3.0 modelDescription.xml says about its own variables, checked before fmpy builds objects from it:
every valueReference a whole number 0 .. 2^32-1 and unique across all variables (FMI 3.0), every attribute that
refers to variables by valueReference (clocks, derivative, previous, Dimension, the ModelStructure's unknowns and
their dependencies) naming one of the kind it must, and a constant periodic clock's interval written down
(intervalDecimal > 0; shiftDecimal, 0 when absent, >= 0). fmpy would raise a bare KeyError ('99') or accept a clock
that is none; each problem here is one line naming the file, the variable (and its line), the attribute, the value
and what is allowed."""
from __future__ import annotations

import math

VARIABLE_TYPES = ("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
                  "Boolean", "String", "Binary", "Enumeration", "Clock")
FLOAT_TYPES = ("Float32", "Float64")
INTEGER_TYPES = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
UNKNOWNS = ("Output", "ContinuousStateDerivative", "ClockedState", "InitialUnknown", "EventIndicator")
VR_MAX = 2**32 - 1


class DescriptionProblem(ValueError):
    """One line: where in modelDescription.xml, the attribute, its value and what is allowed."""


def _variable_elements(root) -> list:
    variables = root.find("ModelVariables")
    return [] if variables is None else [e for e in variables if isinstance(e.tag, str) and e.tag in VARIABLE_TYPES]


def _whole(text: str) -> int | None:
    text = text.strip()
    return int(text) if text.isascii() and text.isdigit() and int(text) <= VR_MAX else None


def check_fmi3_description(root, where: str) -> None:
    """Raise DescriptionProblem for the first problem of the FMI 3.0 description `root` (an lxml element),
    `where` naming the file in the message."""
    elements = _variable_elements(root)
    by_vr: dict[int, object] = {}

    def at(e) -> str:
        return f"{where}: variable {e.get('name')!r} (line {e.sourceline})"

    for e in elements:
        text = e.get("valueReference")
        vr = None if text is None else _whole(text)
        if vr is None:
            raise DescriptionProblem(f"{at(e)}: valueReference={text!r} is not allowed; it needs a whole number "
                                     f"0 .. {VR_MAX}")
        if vr in by_vr:
            first = by_vr[vr]
            raise DescriptionProblem(f"{at(e)}: valueReference=\"{vr}\" is also that of {first.get('name')!r} "
                                     f"(line {first.sourceline}); FMI 3.0 requires every variable's valueReference "
                                     "to be unique")
        by_vr[vr] = e

    def referred(e, attribute: str, text: str, allowed: str):
        """The element whose valueReference `text` is, else DescriptionProblem saying what `attribute` allows."""
        vr = _whole(text)
        if vr is None:
            raise DescriptionProblem(f"{at(e)}: {attribute}={text!r} is not allowed; {allowed}")
        if vr not in by_vr:
            raise DescriptionProblem(f"{at(e)}: {attribute}=\"{text}\": no variable has valueReference {vr}; "
                                     f"{allowed}")
        return by_vr[vr]

    for e in elements:
        _check_references(e, at, referred)
        if e.tag == "Clock":
            _check_clock(e, at)
    _check_structure(root, where, by_vr)


def _check_references(e, at, referred) -> None:
    clocks = e.get("clocks")
    if clocks is not None:
        allowed = "clocks lists valueReferences of Clock variables"
        if not clocks.split():
            raise DescriptionProblem(f"{at(e)}: clocks=\"{clocks}\" is not allowed; {allowed}")
        for text in clocks.split():
            clock = referred(e, "clocks", text, allowed)
            if clock.tag != "Clock":
                raise DescriptionProblem(f"{at(e)}: clocks=\"{clocks}\": valueReference {text} is the {clock.tag} "
                                         f"{clock.get('name')!r}, not a Clock; {allowed}")
        variability = e.get("variability") or ("fixed" if "arameter" in (e.get("causality") or "") else None)
        if variability in ("constant", "fixed") or e.get("causality") == "independent":
            what = e.get("causality") if e.get("causality") == "independent" else f"{variability} variable"
            raise DescriptionProblem(f"{at(e)}: clocks=\"{clocks}\" on a {what}, which does not change at clock "
                                     "ticks; only discrete (or tunable) variables belong to clocks")
    derivative = e.get("derivative")
    if derivative is not None:
        allowed = "derivative names the valueReference of the Float32 or Float64 variable this one is the " \
                  "derivative of"
        if e.tag not in FLOAT_TYPES:
            raise DescriptionProblem(f"{at(e)}: derivative=\"{derivative}\" on a {e.tag}; only Float32 and Float64 "
                                     "variables are derivatives")
        state = referred(e, "derivative", derivative, allowed)
        if state is e or state.tag not in FLOAT_TYPES:
            what = "the variable itself" if state is e else f"the {state.tag} {state.get('name')!r}"
            raise DescriptionProblem(f"{at(e)}: derivative=\"{derivative}\" is {what}; {allowed}")
    previous = e.get("previous")
    if previous is not None:
        allowed = f"previous names the valueReference of another {e.tag} variable (its value at the previous " \
                  "clock tick)"
        other = referred(e, "previous", previous, allowed)
        if other is e or other.tag != e.tag:
            what = "the variable itself" if other is e else f"the {other.tag} {other.get('name')!r}"
            raise DescriptionProblem(f"{at(e)}: previous=\"{previous}\" is {what}; {allowed}")
    for dimension in e.findall("Dimension"):
        text = dimension.get("valueReference")
        if text is None:
            continue
        allowed = "a Dimension's valueReference names an integer structural parameter or constant"
        size = referred(e, "Dimension valueReference", text, allowed)
        if size.tag not in INTEGER_TYPES or not (size.get("causality") == "structuralParameter"
                                                 or size.get("variability") == "constant"):
            raise DescriptionProblem(f"{at(e)}: Dimension valueReference=\"{text}\" is the {size.tag} "
                                     f"{size.get('causality') or 'local'} {size.get('name')!r}; {allowed}")


def _number(text: str | None) -> float | None:
    try:
        return float(text) if text is not None else None
    except ValueError:
        return math.nan


def _check_clock(e, at) -> None:
    """A constant periodic clock states its interval: intervalDecimal > 0, or intervalCounter > 0 over resolution
    (a whole number > 0, 1 when absent); a written intervalDecimal or shiftDecimal is a finite number (interval > 0,
    shift >= 0; shiftDecimal defaults to 0), a written intervalCounter, shiftCounter or resolution a whole number
    (counter > 0, shift >= 0, resolution > 0)."""
    interval, shift = e.get("intervalDecimal"), e.get("shiftDecimal")
    if e.get("intervalVariability") == "constant" and interval is None and e.get("intervalCounter") is None:
        raise DescriptionProblem(f"{at(e)}: the constant clock has neither intervalDecimal nor intervalCounter; FMI "
                                 "3.0 requires a constant periodic clock to state its interval (intervalDecimal > 0, "
                                 "in s, or intervalCounter > 0 with resolution)")
    value = _number(interval)
    if interval is not None and not (math.isfinite(value) and value > 0):
        raise DescriptionProblem(f"{at(e)}: intervalDecimal={interval!r} is not allowed; a clock's interval is a "
                                 "finite number > 0 (s)")
    value = _number(shift)
    if shift is not None and not (math.isfinite(value) and value >= 0):
        raise DescriptionProblem(f"{at(e)}: shiftDecimal={shift!r} is not allowed; a clock's shift is a finite "
                                 "number >= 0 (s)")
    for attribute, least in (("intervalCounter", 1), ("shiftCounter", 0), ("resolution", 1)):
        text = e.get(attribute)
        if text is not None and not (text.strip().isdigit() and int(text) >= least):
            raise DescriptionProblem(f"{at(e)}: {attribute}={text!r} is not allowed; a clock's {attribute} is a "
                                     f"whole number >= {least}")


def _check_structure(root, where: str, by_vr: dict) -> None:
    for tag in UNKNOWNS:
        for u in root.findall(f"ModelStructure/{tag}"):
            here = f"{where}: ModelStructure {tag} (line {u.sourceline})"
            text = u.get("valueReference")
            vr = None if text is None else _whole(text)
            if vr not in by_vr:
                raise DescriptionProblem(f"{here}: valueReference={text!r}: no variable has it; an unknown names "
                                         "the valueReference of a variable")
            variable = by_vr[vr]
            if tag == "Output" and variable.get("causality") != "output":
                causality = variable.get("causality") or "local"
                raise DescriptionProblem(f"{here}: valueReference=\"{text}\" is the {causality} "
                                         f"{variable.get('name')!r}; an Output names an output variable")
            if tag == "ContinuousStateDerivative" and variable.get("derivative") is None:
                raise DescriptionProblem(f"{here}: valueReference=\"{text}\" is {variable.get('name')!r}, which has "
                                         "no derivative attribute; a ContinuousStateDerivative names a derivative")
            dependencies = (u.get("dependencies") or "").split()
            for item in dependencies:
                if _whole(item) not in by_vr:
                    listed = u.get("dependencies")
                    raise DescriptionProblem(f"{here} of {variable.get('name')!r}: dependencies=\"{listed}"
                                             f"\": no variable has valueReference {item}; dependencies lists "
                                             "valueReferences of variables")
            kinds = u.get("dependenciesKind")
            if kinds is not None and len(kinds.split()) != len(dependencies):
                raise DescriptionProblem(f"{here} of {variable.get('name')!r}: dependenciesKind has "
                                         f"{len(kinds.split())} entries for {len(dependencies)} dependencies; it needs "
                                         "one per dependency")


__all__ = ["DescriptionProblem", "check_fmi3_description"]
