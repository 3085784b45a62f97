"""Reports of `check` are well-formed whatever the scenario, run and expectation names hold (control characters,
lone surrogates, escape sequences, carriage returns, `|`, bidirectional overrides, noncharacters): the JUnit XML
parses with lxml (strict, as CI readers) and xml.etree, the Markdown table keeps one row per verdict and seven
cells a row, the terminal table holds no control character, the JSON is strict (no NaN). Each hostile set is
first shown to break the naive form (the check cannot pass vacuously)."""
import json
import random
import unicodedata
from xml.etree import ElementTree

import numpy as np
import pytest
from lxml import etree

from cosim.checks.evaluate import Verdict
from cosim.checks.reporters import json_report, junit_xml, markdown, table
from cosim.platform.text_forms import markdown_cell, one_line, shown, xml_problem, xml_text

# every class of character the writers must handle; each generated name mixes several
HOSTILE = ["\x00", "\x01", "\x07", "\x08", "\x0b", "\x0c", "\x1b[31m", "\x1b]0;title\x07", "\x7f", "\x85", "\x9b",
           "\r", "\n", "\r\n", "\t", "|", "\\|", "<", "&", "]]>", '"', "'", "\u2028", "\u2029", "\u202e", "\ufeff",
           "\ufffe", "\uffff", "\ufdd0", "\ud800", "\udc80", "\udfff", "\U0001f600", "é", "`", "*", "$x$"]


def hostile_names(seed: int, n: int = 40) -> list[str]:
    rng = random.Random(seed)
    return [f"n{i}" + "".join(rng.choice(HOSTILE) + rng.choice("ab ") for _ in range(rng.randint(1, 5)))
            for i in range(n)]


def verdicts_named(names: list[str]) -> list[Verdict]:
    out = []
    for i, name in enumerate(names):
        status = ("PASS", "FAIL", "SKIP")[i % 3]
        out.append(Verdict(scenario=names[-1 - i], source=f"s{i % 2}.yaml", run=names[(i + 1) % len(names)],
                           host="master" if i % 2 else "ecos", name=name, rule="min", metric="overshoot_pct",
                           value=None if status == "SKIP" else (float("nan") if i % 5 == 0 else 1.5 * i),
                           bound=f">= {name}", status=status, message=f"because {name}"))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_hostile_names_break_naive_xml_markdown_and_terminal_output(seed):
    names = hostile_names(seed)
    assert any(xml_problem(n) for n in names)  # raw, they cannot be XML
    with pytest.raises((etree.XMLSyntaxError, ValueError, UnicodeEncodeError)):
        for n in names:
            etree.fromstring(b"<a b=\"" + n.encode("utf-8", "surrogatepass") + b"\"/>")
    rows = ["| " + " | ".join((n, "x")) + " |" for n in names]
    assert len("\n".join(rows).splitlines()) != len(rows) or any(r.count("|") != 3 for r in rows)


@pytest.mark.parametrize("seed", range(4))
def test_junit_parses_strictly_and_keeps_every_case(seed):
    verdicts = verdicts_named(hostile_names(seed))
    data = junit_xml(verdicts, {"s0.yaml": 1.0})
    root = etree.fromstring(data, etree.XMLParser(recover=False))  # strict: one bad character and it raises
    ElementTree.fromstring(data)
    cases = root.findall(".//testcase")
    assert len(cases) == len(verdicts)
    assert int(root.get("tests")) == len(verdicts)
    assert int(root.get("failures")) == sum(v.status == "FAIL" for v in verdicts)
    assert len(root.findall(".//failure")) == sum(v.status == "FAIL" for v in verdicts)
    for case, v in zip(sorted(cases, key=lambda c: c.get("name")), sorted(verdicts, key=lambda v: xml_text(
            v.name if v.host == "master" else f"{v.name} [{v.host}]"))):
        assert case.get("name") == xml_text(v.name if v.host == "master" else f"{v.name} [{v.host}]")
        assert all(xml_problem(a) is None for a in case.attrib.values())


def test_xml_text_keeps_what_xml_can_hold_and_escapes_the_rest():
    plain = "PHD overshoot < 5 % & \"quoted\" 'x' é \U0001f600 tab\tline\nbreak"
    assert xml_text(plain) == plain
    assert xml_text("a\x01b") == "a\\x01b" and xml_text("a\udc80") == "a\\udc80" and xml_text("\uffff") == "\\uffff"
    for code in list(range(0x20)) + [0x7F, 0x85, 0xD800, 0xDFFF, 0xFFFE, 0xFFFF, 0xFDD0]:
        c = chr(code)
        escaped = xml_text(c)
        etree.fromstring(f"<a b=\"{escaped}\">{escaped}</a>".encode("utf-8"))  # never raises


@pytest.mark.parametrize("seed", range(4))
def test_markdown_keeps_one_row_per_verdict_and_seven_cells(seed):
    verdicts = verdicts_named(hostile_names(seed))
    text = markdown(verdicts, 1.0)
    text.encode("utf-8")  # no lone surrogate: the file can be written
    rows = [line for line in text.split("\n") if line.startswith("| ") and not line.startswith("| scenario")]
    assert len(rows) == len(verdicts)
    assert len(text.splitlines()) == len(text.rstrip("\n").split("\n"))  # no CR, NEL, LS, PS, VT or FF inside
    for row in rows:
        cells = [c for c in _split_row(row)]
        assert len(cells) == 7, row
        assert all(c.isprintable() or c == " " for c in row)


def _split_row(row: str) -> list[str]:
    """A GitHub table row split as GitHub splits it: at each `|` not escaped by a backslash."""
    cells, cell, i = [], "", 1
    body = row.strip()
    while i < len(body) - 1:
        if body[i] == "\\" and body[i + 1] == "|":
            cell += "\\|"
            i += 2
            continue
        if body[i] == "|":
            cells.append(cell)
            cell = ""
        else:
            cell += body[i]
        i += 1
    return cells + [cell]


def test_markdown_cell_contrast_a_raw_carriage_return_cuts_the_row():
    assert len(("| a\rb | c |").splitlines()) == 2
    assert len(("| " + markdown_cell("a\rb") + " | c |").splitlines()) == 1
    assert _split_row("| " + markdown_cell("a|b") + " | c |") == [" a\\|b ", " c "]


@pytest.mark.parametrize("seed", range(4))
def test_terminal_table_and_messages_hold_no_control_character(seed):
    verdicts = verdicts_named(hostile_names(seed))
    text = table(verdicts)
    text.encode("utf-8")
    for line in text.split("\n"):
        bad = [c for c in line if not (c.isprintable() or c == " ")]
        assert not bad, (line, bad)
    assert all(one_line(n).isprintable() for n in hostile_names(seed))
    assert shown("\x1b[2J") == "\\x1b[2J"


def test_terminal_columns_align_in_display_width():
    verdicts = verdicts_named(["wide 漢字", "ascii", "x"])
    lines = table(verdicts).split("\n")[:5]

    def column_of_host(line: str) -> int:  # display columns before the host cell (master/ecos, in no name)
        start = min(i for i in (line.find(" master"), line.find(" ecos"), line.find(" host")) if i >= 0)
        return sum(2 if unicodedata.east_asian_width(c) in "WF" else 1 for c in line[:start])

    assert len({column_of_host(line) for line in lines if not line.startswith("-")}) == 1, lines


@pytest.mark.parametrize("seed", range(2))
def test_json_report_is_strict_json(seed):
    verdicts = verdicts_named(hostile_names(seed))
    assert any(v.value is not None and np.isnan(v.value) for v in verdicts)
    text = json_report(verdicts, 1.0)

    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")

    data = json.loads(text, parse_constant=refuse)
    assert len(data["verdicts"]) == len(verdicts)
    assert [d["value"] for d in data["verdicts"]][0] is None  # NaN is null
    with pytest.raises(ValueError):  # contrast: Python's default JSON writes NaN, which strict readers refuse
        json.loads(json.dumps({"v": float("nan")}), parse_constant=refuse)
