"""Verdicts as a terminal table, JUnit XML (as pytest writes it: testsuites/testsuite/testcase, failure with the
value and the bound, counts in attributes; GitHub, GitLab and Jenkins read it), a Markdown summary fit for
$GITHUB_STEP_SUMMARY, and JSON. Names and messages come from scenario files and FMUs: each report escapes them for
its format (cosim.platform.text_forms: the terminal, XML 1.0, a Markdown cell, strict JSON)."""
from __future__ import annotations

import json
import socket
from collections import defaultdict
from datetime import datetime, timezone
from xml.etree.ElementTree import Element, SubElement, tostring

from cosim.checks.evaluate import Verdict
from cosim.platform.text_forms import display_width, json_ready, markdown_cell, shown, xml_text


def _value(v: Verdict) -> str:
    return "-" if v.value is None else f"{v.value:.6g}"


def _rows(verdicts: list[Verdict]) -> list[tuple]:
    return [(v.scenario, v.run, v.host, v.name, _value(v), v.bound, v.status) for v in verdicts]


HEADER = ("scenario", "run", "host", "expectation", "value", "bound", "result")


def table(verdicts: list[Verdict]) -> str:
    """One line per verdict, columns aligned; failures repeat their message below the table."""
    rows = [[shown(c) for c in r] for r in [HEADER] + _rows(verdicts)]
    widths = [max(display_width(r[i]) for r in rows) for i in range(len(HEADER))]
    lines = ["  ".join(c + " " * (w - display_width(c)) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    failed = [v for v in verdicts if v.status == "FAIL"]
    if failed:
        lines += ["", "failed:"] + [f"  {shown(v.id)}: {shown(v.message)}" for v in failed]
    return "\n".join(lines)


def summary_line(verdicts: list[Verdict], seconds: float) -> str:
    n = defaultdict(int)
    for v in verdicts:
        n[v.status] += 1
    return (f"{n['PASS']} passed, {n['FAIL']} failed, {n['SKIP']} skipped of {len(verdicts)} expectations "
            f"in {seconds:.1f} s")


def junit_xml(verdicts: list[Verdict], seconds_by_scenario: dict | None = None) -> bytes:
    """One testsuite per scenario file, one testcase per verdict (classname: scenario and run, name: the
    expectation and its host); only the elements and attributes of the common JUnit schema (Jenkins'
    junit-10.xsd), so strict readers take it."""
    seconds_by_scenario = seconds_by_scenario or {}
    suites: dict[str, list[Verdict]] = defaultdict(list)
    for v in verdicts:
        suites[v.source].append(v)
    x = xml_text  # every name and message: no character XML 1.0 cannot hold reaches the file
    root = Element("testsuites", name="phd-cosim check")
    totals = defaultdict(float)
    stamp = datetime.now(timezone.utc).replace(microsecond=0).isoformat()
    for source, members in suites.items():
        failures = sum(v.status == "FAIL" for v in members)
        skipped = sum(v.status == "SKIP" for v in members)
        seconds = float(seconds_by_scenario.get(source, 0.0))
        suite = SubElement(root, "testsuite", name=x(members[0].scenario), tests=str(len(members)),
                           failures=str(failures), errors="0", skipped=str(skipped), time=f"{seconds:.3f}",
                           timestamp=stamp, hostname=x(socket.gethostname()))
        for v in members:
            case = SubElement(suite, "testcase", classname=x(f"{v.scenario}.{v.run}"),
                              name=x(v.name if v.host == "master" else f"{v.name} [{v.host}]"), time="0.000")
            if v.status == "FAIL":
                failure = SubElement(case, "failure", message=x(v.message), type="ExpectationFailed")
                failure.text = x(f"{v.id}\nvalue: {_value(v)}\nallowed: {v.bound}\n{v.message}")
            elif v.status == "SKIP":
                SubElement(case, "skipped", message=x(v.message))
        for key, n in (("tests", len(members)), ("failures", failures), ("skipped", skipped), ("time", seconds)):
            totals[key] += n
    root.set("tests", str(int(totals["tests"])))
    root.set("failures", str(int(totals["failures"])))
    root.set("errors", "0")
    root.set("skipped", str(int(totals["skipped"])))
    root.set("time", f"{totals['time']:.3f}")
    return b'<?xml version="1.0" encoding="utf-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def markdown(verdicts: list[Verdict], seconds: float) -> str:
    """A summary line, then the failures first, then every verdict."""
    icon = {"PASS": "✅ PASS", "FAIL": "❌ FAIL", "SKIP": "⏭ SKIP"}
    ordered = sorted(verdicts, key=lambda v: {"FAIL": 0, "SKIP": 1, "PASS": 2}[v.status])
    lines = ["## phd-cosim check", "", summary_line(verdicts, seconds), "",
             "| scenario | run | host | expectation | value | bound | result |", "|---|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(markdown_cell(c) for c in (v.scenario, v.run, v.host, v.name, _value(v), v.bound,
                                                    icon[v.status])) + " |" for v in ordered]
    return "\n".join(lines) + "\n"


def json_report(verdicts: list[Verdict], seconds: float) -> str:
    counts = {s: sum(v.status == s for v in verdicts) for s in ("PASS", "FAIL", "SKIP")}
    return json.dumps(json_ready({"counts": counts, "seconds": seconds, "verdicts": [v.as_dict() for v in verdicts]}),
                      indent=1, allow_nan=False)
