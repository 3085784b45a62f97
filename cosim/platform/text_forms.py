"""Text from files and FMUs (names, messages) made safe for the format it is written in: a terminal, XML 1.0
(JUnit reports, SSP), a Markdown table cell, JSON. Each writer of the tool uses the one function for its format;
an escaped character is written as Python writes it in a string (`\\x1b`, `\\n`, `\\udc80`), so it stays readable
and is never taken for markup, a line break or a terminal command."""
from __future__ import annotations

import functools
import math
import re
import unicodedata

# XML 1.0 Char: #x9 | #xA | #xD | [#x20-#xD7FF] | [#xE000-#xFFFD] | [#x10000-#x10FFFF] (no other control
# character, no lone surrogate, not U+FFFE or U+FFFF).
_NOT_XML = "[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"
# ... and what XML 1.0 "discourages" as well (C1 controls, noncharacters): strict readers warn on them.
_NOT_PLAIN_XML = "[^\t\n\r\x20-\x7e\xa0-\ud7ff\ue000-\ufdcf\ufdf0-\ufffd\U00010000-\U0010ffff]"
# What ends a line for some reader: CR, LF, VT, FF, NEL, LINE and PARAGRAPH SEPARATOR (str.splitlines' set).
_LINE_BREAK = "\r\n|[\n\r\v\f\x1c-\x1e\x85\u2028\u2029]"


@functools.cache
def _pattern(text: str) -> re.Pattern:
    """The compiled pattern, compiled on first use (these character classes take tens of ms to compile: a run that
    writes no XML or Markdown does not pay for them)."""
    return re.compile(text)


def shown(text) -> str:
    """`text` as a terminal shows it safely: every character that is not printable (line breaks, escape
    sequences, bidirectional overrides, lone surrogates) as its escape (\\n, \\x1b, \\u202e, \\udc80)."""
    return "".join(c if c.isprintable() or c == " " else _escape(c) for c in str(text))


def _escape(c: str) -> str:
    if 0xD800 <= ord(c) <= 0xDFFF:  # a lone surrogate: unicode_escape cannot encode it
        return f"\\u{ord(c):04x}"
    return c.encode("unicode_escape").decode("ascii")


def one_line(text) -> str:
    """A message for one terminal line: runs of whitespace (line breaks too) as one space, the rest as by shown."""
    return shown(" ".join(str(text).split()))


def display_width(text: str) -> int:
    """Terminal columns `text` takes: East Asian wide and full-width characters 2, combining marks 0, others 1."""
    return sum(0 if unicodedata.combining(c) else 2 if unicodedata.east_asian_width(c) in "WF" else 1 for c in text)


def xml_text(text) -> str:
    """`text` with every character XML 1.0 cannot hold (controls, lone surrogates, U+FFFE/U+FFFF) or discourages
    (C1 controls, noncharacters) as its escape; markup characters are left to the XML serializer."""
    return _pattern(_NOT_PLAIN_XML).sub(lambda m: _escape(m[0]), str(text))


def xml_problem(text) -> str | None:
    """Why `text` cannot be written as XML 1.0 at all ('U+0001 at position 3'), None when it can."""
    found = _pattern(_NOT_XML).search(str(text))
    return None if found is None else f"U+{ord(found[0]):04X} at position {found.start()}"


def markdown_cell(text) -> str:
    """`text` as one cell of a Markdown (GitHub) table: line breaks as `<br>`, `|` as `\\|`, the
    other non-printable characters escaped; the cell never ends its row or splits into two cells."""
    text = _pattern(_LINE_BREAK).sub("<br>", str(text))
    return shown(text).replace("|", "\\|")


def plot_text(text) -> str:
    """`text` as matplotlib draws it literally, for any label, title or legend entry made from a name: control
    characters and line breaks escaped as by shown (no glyph is missing, no entry spans lines), every `$` escaped
    (no mathtext is parsed, so none can raise), and a leading `_` kept visible (matplotlib leaves legend entries
    that start with `_` out) by a zero-width space before it."""
    text = shown(text).replace("$", r"\$")
    return "\u200b" + text if text.startswith("_") else text


def json_number(value):
    """A float for JSON (RFC 8259 has no NaN or infinity): NaN -> None (null), +-inf -> the text 'inf' / '-inf';
    any other value is returned as it is."""
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def json_ready(data):
    """`data` (dicts, lists, tuples, scalars) with every non-finite float replaced as by json_number."""
    if isinstance(data, dict):
        return {k: json_ready(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [json_ready(v) for v in data]
    return json_number(data)


__all__ = ["display_width", "json_number", "json_ready", "markdown_cell", "one_line", "plot_text", "shown",
           "xml_problem", "xml_text"]
