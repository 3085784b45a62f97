"""Command-line run options turned into a System: start values, input tables from CSV, recorded-variable patterns.

Names are `component.variable`; for a system of one component the component may be left out (`k=30`, as fmpy)."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

from cosim.master.discrete_signals import DISCRETE_TYPES, allowed_values, fits
from cosim.platform.csv_rows import read_csv_rows
from cosim.platform.globs import glob_filter, is_glob
from cosim.platform.wording import article
from cosim.master.system import System
from cosim.master.coupling import RECORD_DTYPES
from cosim.master.fmi.variable_types import array_problem, loop_variables

INTERPOLATIONS = ("auto", "hold", "linear")


def qualify(system: System, name: str, option: str) -> tuple[str, str]:
    """(component, variable) for `name`; ValueError names the option, the name and the components."""
    components = [c.name for c in system.components]
    component, dot, variable = name.partition(".")
    if dot and component in components and variable:
        return component, variable
    if len(components) == 1:
        return components[0], name
    if dot and component and variable and option == "--set":
        return component, variable  # cosim.cli.set_option names the unknown component, with a close candidate
    if dot and component and variable:
        from cosim.platform.did_you_mean import did_you_mean

        raise ValueError(f"{option}: no component named {component!r}; the system has {sorted(components)}"
                         + did_you_mean(component, components))
    raise ValueError(f"{option} {name!r}: expected component.variable with a component from {components}")


def qualified_sets(system: System, sets: Sequence[str], pairs: Sequence[str] = ()) -> list[str]:
    """`--set NAME=VALUE` items and fmpy's `--start-values NAME VALUE ...` pairs as `component.variable=value`
    items (cosim.cli.set_option parses and checks those); a single FMU's component may be left out."""
    if len(pairs) % 2:
        raise ValueError(f"--start-values {' '.join(pairs)}: expected pairs NAME VALUE")
    items = []
    for item in list(sets) + [f"{pairs[i]}={pairs[i + 1]}" for i in range(0, len(pairs), 2)]:
        name, equals, text = item.partition("=")
        if not (equals and name.strip()):
            raise ValueError(f"--set {item!r}: expected component.variable=number (for a single FMU the "
                             "component may be left out)")
        component, variable = qualify(system, name.strip(), "--set")
        items.append(f"{component}.{variable}={text}")
    return items


def input_table_signals(system: System, path, interpolation: str = "auto") -> dict:
    """Signals from a CSV table: first column time [s] (non-decreasing; a repeated time is a jump), then one
    column per input. 'auto' interpolates continuous Real inputs linearly and holds discrete ones (fmpy's rule);
    before the first row the first value, after the last the last. Integer/Enumeration and Boolean columns are
    always held and must hold whole numbers / 0 and 1 (`True`/`False` cells, as result CSVs write them, are 1/0)."""
    from cosim.master.fmi.files import open_fmu
    from cosim.master.signals import Table, cell_number  # loaded where a run has an --input table

    path = Path(path)
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"--interpolation {interpolation!r}: choose one of {list(INTERPOLATIONS)}")
    rows = [r for r in read_csv_rows(path, f"--input {path}") if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2 or len(rows[0]) < 2:
        raise ValueError(f"--input {path}: expected a header 'time,input,...' and at least one row")
    header = [h.strip() for h in rows[0]]
    columns = list(zip(*[[_float(path, i + 2, j, cell, cell_number) for j, cell in enumerate(r)] for i, r in
                         enumerate(rows[1:]) if _width(path, i + 2, r, len(header))]))
    times = columns[0]
    if any(b < a for a, b in zip(times, times[1:])):
        raise ValueError(f"--input {path}: the time column decreases; it must not")
    components = {c.name: c for c in system.components}
    signals, by_name = {}, {}
    for name, values in zip(header[1:], columns[1:]):
        component, variable = qualify(system, name, f"--input {path}: column")
        md, _ = open_fmu(component, components[component].fmu)
        if component not in by_name:  # one dict per FMU, not a scan of its variables per column
            by_name[component] = {v.name: v for v in loop_variables(md)}
        v = by_name[component].get(variable)
        if v is None or v.causality != "input":
            inputs = [v.name for v in loop_variables(md) if v.causality == "input"]
            shown = inputs if len(inputs) <= 20 else inputs[:20] + [f"... ({len(inputs)} inputs)"]
            raise ValueError(f"--input {path}: column {name!r} is not an input of {component}; its inputs: {shown}")
        mode = interpolation
        if mode == "auto":
            mode = "linear" if v.type == "Real" and v.variability == "continuous" else "hold"
        if v.type in DISCRETE_TYPES:
            _check_discrete_column(path, name, v.type, mode, times, values)
        signals[f"{component}.{variable}"] = Table(tuple(times), tuple(values), mode)
    return signals


def _check_discrete_column(path, name: str, kind: str, mode: str, times, values) -> None:
    """An Integer/Enumeration/Boolean column is held, and holds only values its input takes (ValueError)."""
    if mode != "hold":
        raise ValueError(f"--input {path}: column {name!r} drives {article(kind)} input, which is held between "
                         f"rows; --interpolation {mode} applies to Real inputs only (use auto or hold)")
    for line, value in enumerate(values, start=2):
        if not fits(kind, value):
            raise ValueError(f"--input {path}: column {name!r}, row {line - 1} (t = {times[line - 2]!r} s): "
                             f"{value!r} is not allowed; {article(kind)} input takes {allowed_values(kind)}")


def _width(path, line: int, row: list, width: int) -> bool:
    if len(row) != width:
        raise ValueError(f"--input {path}: line {line} has {len(row)} cells, the header {width}")
    return True


def _float(path, line: int, column: int, cell: str, cell_number) -> float:
    """The number in a cell (cell_number: cosim.master.signals'); `True`/`False` (as result CSVs write Booleans, any
    case) are 1.0/0.0."""
    value = cell_number(cell)
    if value != value and cell.strip().lower() != "nan":
        raise ValueError(f"--input {path}: line {line}, column {column + 1}: {cell!r} is not a number")
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"--input {path}: line {line}, column {column + 1}: {cell!r} is not a finite number")
    return value


def expand_record(system: System, patterns: Sequence[str]) -> tuple[str, ...]:
    """Recorded names from names or glob patterns (`plant.*`, `*.tau`), over every numeric variable (Real,
    Integer, Enumeration, Boolean) of every component, in the FMUs' order, each name once; patterns never match a
    variable named `time` (as fmpy: the result's time column is the simulation time; name it in full to record
    it). A variable's exact name is itself even with glob characters in it (`x[1]`). A pattern that matches nothing
    is refused (a plain name is kept as it is, for the FMU checks to name).
    Empty patterns: empty (default)."""
    from cosim.master.fmi.files import open_fmu

    if not patterns:
        return ()
    available, arrays = [], {}  # scalars to match; arrays (qualified name -> refusal) to name when only they match
    variables = {}
    for c in system.components:
        md, _ = open_fmu(c.name, c.fmu)
        variables[c.name] = {v.name: v for v in loop_variables(md)}
        for v in variables[c.name].values():
            if v.type in RECORD_DTYPES and v.name != "time":
                if getattr(v, "shape", ()):
                    arrays[f"{c.name}.{v.name}"] = array_problem(c.name, v.name, variables[c.name])
                else:
                    available.append(f"{c.name}.{v.name}")
    known = set(available)
    chosen: dict[str, None] = {}  # ordered and linear in the names
    for pattern in patterns:
        qualified = pattern if len(system.components) > 1 or pattern.startswith(system.components[0].name + ".") \
            else f"{system.components[0].name}.{pattern}"
        component, _, name = qualified.partition(".")
        problem = array_problem(component, name, variables[component]) if component in variables else None
        if problem:  # an array, or an element of one ('y[1]'): refused by name, not matched as a glob
            raise ValueError(f"--record {pattern[:80]!r}: {problem}")
        if not is_glob(qualified) or qualified in known:
            # a plain name, or a variable's exact name that has glob characters (`x[1]`): checked with the FMUs
            # (cosim.master.start_values)
            chosen[qualified] = None
            continue
        matches = glob_filter(available, qualified, "--record")
        if not matches and glob_filter(list(arrays), qualified, "--record"):
            raise ValueError(f"--record {pattern[:80]!r} matches only arrays: "
                             f"{arrays[glob_filter(list(arrays), qualified, '--record')[0]]}")
        if not matches:
            raise ValueError(f"--record {pattern[:80]!r} matches no variable; e.g. {', '.join(available[:6])}")
        chosen.update(dict.fromkeys(matches))
    return tuple(chosen)


def check_names(system: System) -> None:
    """Every connection, signal and start value names a variable its FMU has, of the right causality
    (connections output -> input, signals on inputs); ValueError names the first that does not."""
    from cosim.master.fmi.files import open_fmu
    from cosim.master.system import split_name

    variables = {c.name: {v.name: v for v in loop_variables(open_fmu(c.name, c.fmu)[0])} for c in system.components}

    def find(name: str, causality: str | None, what: str):
        component, variable = split_name(name)
        if component not in variables:
            raise ValueError(f"{what} {name}: no component named {component!r}; the system has {sorted(variables)}")
        problem = array_problem(component, variable, variables[component])
        if problem:
            raise ValueError(f"{what} {name}: {problem}")
        if variable not in variables[component]:
            raise ValueError(f"{what} {name}: component {component!r} has no variable {variable!r}")
        found = variables[component][variable]
        if causality and found.causality != causality:
            raise ValueError(f"{what} {name}: {variable} is a {found.causality}, not an {causality}")

    for c in system.connections:
        find(c.source, "output", f"connection {c.source} -> {c.target}:")
        find(c.target, "input", f"connection {c.source} -> {c.target}:")
    for target in system.signals:
        find(target, "input", "signal on")
    for c in system.components:
        for variable in c.start_values:
            find(f"{c.name}.{variable}", None, "start value of")
