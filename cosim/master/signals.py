"""External signals for FMU inputs: functions of time t [s] -> value, built from plain data.

Each signal is evaluated at the start of every macro step and held over it (like an FMU output). A switching
instant within 1e-12 s (relative) of a grid point lands on that grid point.
"""
from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from cosim.platform.bounded_read import regular_file_problem
from cosim.platform.csv_rows import read_csv_rows

EPS = 1e-12
BOOLEAN_CELLS = {"true": 1.0, "false": 0.0}  # a CSV cell's Boolean (any case: True, FALSE), as a number


def cell_number(text: str, boolean: bool = True) -> float:
    """The number in a CSV cell: ASCII decimal or float text (no `_`, no other scripts' digits, which Python's
    float() would take), or with `boolean` a true/false word in any case as 1.0/0.0; NaN when it is neither (the
    callers name the cell)."""
    word = text.strip()
    if boolean and word.lower() in BOOLEAN_CELLS:
        return BOOLEAN_CELLS[word.lower()]
    if not word.isascii() or "_" in word:
        return math.nan
    try:
        return float(word)
    except ValueError:
        return math.nan


def _reached(t: float, instant: float) -> bool:
    return t >= instant - EPS * max(1.0, abs(instant))


@dataclass(frozen=True)
class Constant:
    value: float

    def __call__(self, t: float) -> float:
        return self.value


@dataclass(frozen=True)
class Step:
    """`before` until `time` [s], `after` from then on."""

    time: float
    after: float
    before: float = 0.0

    def __call__(self, t: float) -> float:
        return self.after if _reached(t, self.time) else self.before


@dataclass(frozen=True)
class Ramp:
    """`offset` until start_time, then rising with `slope` [unit/s] for `duration` [s] (inf: forever)."""

    slope: float
    start_time: float = 0.0
    offset: float = 0.0
    duration: float = math.inf

    def __call__(self, t: float) -> float:
        elapsed = min(max(t - self.start_time, 0.0), self.duration)
        return self.offset + self.slope * elapsed


@dataclass(frozen=True)
class Sine:
    """offset + amplitude*sin(omega*(t - start_time) + phase) from start_time on, `offset` before; omega [rad/s]."""

    amplitude: float
    omega: float
    phase: float = 0.0
    offset: float = 0.0
    start_time: float = 0.0

    def __call__(self, t: float) -> float:
        if not _reached(t, self.start_time):
            return self.offset
        return self.offset + self.amplitude * math.sin(self.omega * (t - self.start_time) + self.phase)


@dataclass(frozen=True)
class Chirp:
    """amplitude*sin(phi(t)) between start_time and start_time + duration, 0 outside; frequency sweeping from
    omega0 to omega1 [rad/s], linearly ('linear') or geometrically ('exponential') in time."""

    amplitude: float
    omega0: float
    omega1: float
    duration: float
    start_time: float = 0.0
    sweep: str = "linear"

    def __post_init__(self):
        if self.sweep not in ("linear", "exponential"):
            raise ValueError(f"chirp sweep = {self.sweep!r} is not allowed; it must be 'linear' or 'exponential'")
        if not self.duration > 0.0:
            raise ValueError(f"chirp duration = {self.duration!r} is not allowed; it must be > 0")
        if self.sweep == "exponential" and not (self.omega0 > 0.0 and self.omega1 > 0.0):
            raise ValueError("an exponential chirp needs omega0 > 0 and omega1 > 0")

    def omega(self, t: float) -> float:
        """Instantaneous frequency [rad/s] at t."""
        s = min(max(t - self.start_time, 0.0), self.duration) / self.duration
        if self.sweep == "linear":
            return self.omega0 + (self.omega1 - self.omega0) * s
        return self.omega0 * (self.omega1 / self.omega0) ** s

    def __call__(self, t: float) -> float:
        tau = t - self.start_time
        if tau < 0.0 or tau > self.duration:
            return 0.0
        if self.sweep == "linear":
            phase = self.omega0 * tau + 0.5 * (self.omega1 - self.omega0) / self.duration * tau * tau
        else:
            rate = math.log(self.omega1 / self.omega0) / self.duration
            phase = self.omega0 / rate * math.expm1(rate * tau) if rate else self.omega0 * tau
        return self.amplitude * math.sin(phase)


@dataclass(frozen=True)
class Table:
    """Piecewise signal through (times [s], values): 'hold' keeps each value until the next time, 'linear'
    interpolates; before the first time the first value, after the last the last."""

    times: tuple
    values: tuple
    interpolation: str = "hold"
    # the CSV file the table was read from (an input no output may replace); not part of the signal's value
    source: Path | None = field(default=None, compare=False, repr=False, metadata={"value": False})

    def __post_init__(self):
        if self.interpolation not in ("hold", "linear"):
            raise ValueError(f"table interpolation = {self.interpolation!r} is not allowed; use 'hold' or 'linear'")
        if len(self.times) != len(self.values) or not self.times:
            raise ValueError("a table needs as many values as times, at least one")
        bad = [t for t in self.times if not _finite_time(t)][:1]
        if bad:  # NaN compares false with everything: 'must not decrease' alone would pass it
            raise ValueError(f"table time {bad[0]!r} is not allowed; times must be finite numbers [s]")
        if any(b < a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("table times must not decrease")

    @classmethod
    def from_csv(cls, path, column: str | None = None, interpolation: str = "hold") -> "Table":
        """First column time [s]; `column` (default: the second) the values (`True`/`False` cells: 1.0/0.0)."""
        return cls(*_csv_columns(path, read_csv_rows(path), column), interpolation, source=Path(path))

    def __call__(self, t: float) -> float:
        """The value from t [s] on: a repeated time's last row (its first only at or before the first time, as
        fmpy's Input.interpolate)."""
        if t <= self.times[0]:
            return self.values[0]
        i = bisect_right(self.times, t + EPS * max(1.0, abs(t))) - 1
        if i >= len(self.times) - 1 or self.interpolation == "hold":
            return self.values[i]
        t0, t1, v0, v1 = self.times[i], self.times[i + 1], self.values[i], self.values[i + 1]
        w0 = (t1 - t) / (t1 - t0)  # fmpy's Input.interpolate, operation for operation: the same floats
        return w0 * v0 + (1 - w0) * v1


def _finite_time(t) -> bool:
    try:
        return not isinstance(t, bool) and math.isfinite(t)
    except TypeError:
        return False


def value_before(signal, t: float) -> float:
    """The signal's value just before t [s], what fmpy's Input sets at initialization: a table's rows before t
    (a repeated time's first row; 'hold' the row before it); other signals their value at t."""
    if not isinstance(signal, Table) or t <= signal.times[0]:
        return signal(t) if not isinstance(signal, Table) else signal.values[0]
    i = bisect_left(signal.times, t)
    if i == len(signal.times):
        return signal.values[-1]
    if signal.interpolation == "hold":
        return signal.values[i - 1]
    t0, t1, v0, v1 = signal.times[i - 1], signal.times[i], signal.values[i - 1], signal.values[i]
    w0 = (t1 - t) / (t1 - t0)
    return w0 * v0 + (1 - w0) * v1


def _csv_columns(path, rows: list[list[str]], column: str | None) -> tuple[tuple, tuple]:
    """(times, values) of a CSV table's rows; ValueError naming the file, the line and what is wrong."""
    if not rows or not any(rows[0]):
        raise ValueError(f"{path}: is empty; a table needs a header line (time, then value columns) and rows")
    header = [name.strip() for name in rows[0]]
    if column is not None and column not in header[1:]:
        raise ValueError(f"{path}: has no column {column!r}; its columns are {header[1:]}")
    if len(header) < 2:
        raise ValueError(f"{path}: line 1: a table needs a time column and at least one value column")
    k = header.index(column) if column else 1
    times, values = [], []
    for line, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}: line {line} has {len(row)} fields, the header has {len(header)}")
        time, value = cell_number(row[0], boolean=False), cell_number(row[k])
        for text, number in ((row[0], time), (row[k], value)):
            if not math.isfinite(number):
                raise ValueError(f"{path}: line {line}: {text!r} is not a finite number")
        times.append(time)
        values.append(value)
        if len(times) > 1 and times[-1] < times[-2]:
            raise ValueError(f"{path}: line {line}: time {row[0]} is before {times[-2]!r}; times must not decrease")
    if not times:
        raise ValueError(f"{path}: has a header but no rows")
    return tuple(times), tuple(values)


@dataclass(frozen=True)
class FromCallable:
    """Any Python function of t [s]."""

    function: Callable[[float], float]

    def __call__(self, t: float) -> float:
        return float(self.function(t))


KINDS = {"constant": Constant, "step": Step, "ramp": Ramp, "sine": Sine, "chirp": Chirp, "table": Table}


def table_csv_path(text, base_dir: Path | None, allow_outside: bool = False) -> Path:
    """The CSV file a table's `csv: text` names, relative to base_dir (the folder of the file it was read from).
    A path that leads outside base_dir (absolute, `..`, a symbolic link out) is refused unless allow_outside, so
    a file from someone else cannot make the tool read, or echo, a file elsewhere on the machine."""
    if not isinstance(text, str) or not text:
        raise ValueError(f"table csv = {text!r}: expected the name of a CSV file")
    path = Path(text)
    if base_dir is None:
        return path
    path = path if path.is_absolute() else Path(base_dir) / path
    if not allow_outside and not path.resolve().is_relative_to(Path(base_dir).resolve()):
        raise ValueError(f"table csv {text!r} is outside the folder {base_dir} of the file that names it; only "
                         "files in that folder or below are read (--allow-outside-paths allows others)")
    problem = regular_file_problem(path)
    if problem:
        raise ValueError(f"table csv {text!r}: {path} {problem}")
    return path


def signal_from_dict(spec: dict, base_dir: Path | None = None, allow_outside: bool = False):
    """Build a signal from plain data, e.g. {'kind': 'step', 'time': 0.0, 'after': 1.0}; a table may name a CSV
    file ({'kind': 'table', 'csv': 'path.csv', 'column': 'tau'}) relative to base_dir (see table_csv_path)."""
    spec = dict(spec)
    kind = spec.pop("kind", None)
    if kind not in KINDS:
        raise ValueError(f"signal kind = {kind!r} is not known; choose one of {sorted(KINDS)}")
    if kind == "table" and "csv" in spec:
        return Table.from_csv(table_csv_path(spec.pop("csv"), base_dir, allow_outside), **spec)
    if kind == "table":
        spec["times"], spec["values"] = tuple(spec["times"]), tuple(spec["values"])
    try:
        return KINDS[kind](**spec)
    except TypeError as error:
        raise ValueError(f"signal of kind {kind!r}: {error}") from None


def signal_to_dict(signal) -> dict:
    """Plain data for signal_from_dict; a FromCallable cannot be written down and is refused."""
    for kind, cls in KINDS.items():
        if type(signal) is cls:
            data = {"kind": kind}
            for name, spec in signal.__dataclass_fields__.items():
                if not spec.metadata.get("value", True):
                    continue  # where it came from (Table.source), not what it is
                value = getattr(signal, name)
                data[name] = list(value) if isinstance(value, tuple) else value
            return data
    raise ValueError(f"signal {signal!r} is a Python callable; only data signals can be written to a file")
