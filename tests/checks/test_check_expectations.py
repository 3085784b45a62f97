"""Every expectation kind of `expect:` passes on measurements built to pass and fails, naming the value and the
bound, on ones built to fail; bad entries are refused in one line naming file, key and value; the JUnit report
is well-formed and counts what it holds."""
import math

import numpy as np
import pytest
import yaml
from lxml import etree

from cosim.analysis import pd_overshoot_pct, phd_overshoot_pct
from cosim.checks.evaluate import evaluate
from cosim.checks.execute import RunRecord
from cosim.checks.reporters import junit_xml, markdown
from cosim.checks.spec import ExpectationError, read_expectations

SCENARIO = {"name": "S", "kind": "step", "inertias": [1.0, 2.0], "target": 1.0, "nominal_inertia": 1.0,
            "simulation": {"step": 1e-3, "stop_time": 1.0},
            "cases": [{"name": "A", "pd": {"k": 1.0, "b": 0.5}, "phd": {"k": 1.0, "beta": 0.5}}]}
BETA = 0.5


def records(phd=(30.0, 30.5), pd=(20.0, 40.0), settled=True, host="master", shift=0.0):
    """Runs of SCENARIO: PHD and PD overshoots at inertias 1 and 2, with eq. (6) / (11) as predictions."""
    out = []
    for controller, values in (("PHD", phd), ("PD", pd)):
        for inertia, value in zip((1.0, 2.0), values):
            t = np.arange(5) * 1e-3
            predicted = phd_overshoot_pct(BETA) if controller == "PHD" else pd_overshoot_pct(0.25 / math.sqrt(inertia))
            out.append(RunRecord(f"A/{controller}/{inertia:g}", {"case": "A", "controller": controller,
                                                                "inertia": inertia}, host,
                                 {"overshoot_pct": value, "settling_time_s": 0.5 if settled else None},
                                 {"overshoot_pct": predicted}, (t, np.sin(t) + shift)))
    return out


def verdicts(entry: dict, base=None, halved=None, hosts=("master",), extra=None):
    expectations = read_expectations({**SCENARIO, "expect": [entry]}, "s.yaml")
    data = {("s.yaml", "base", "master"): base if base is not None else records()}
    if halved is not None:
        data["s.yaml", "halved", "master"] = halved
    data.update(extra or {})
    return evaluate(expectations, data, hosts)


def statuses(vs):
    return [v.status for v in vs]


PHD_EQ6 = phd_overshoot_pct(BETA)  # 57.735 %


@pytest.mark.parametrize("entry,good,bad", [
    ({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "min": 25.0, "max": 35.0},
     records(), records(phd=(30.0, 36.0))),
    ({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "near": "predicted", "tol": 1.0},
     records(phd=(PHD_EQ6 + 0.5, PHD_EQ6 - 0.9)), records(phd=(PHD_EQ6, PHD_EQ6 + 1.2))),
    ({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "near": 30.0, "rtol": 0.02},
     records(phd=(29.5, 30.5)), records(phd=(30.0, 30.7))),
    ({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "spread": {"max": 1.0}},
     records(phd=(30.0, 30.9)), records(phd=(30.0, 31.1))),
    ({"metric": "overshoot_pct", "spread_ratio": {"of": ["PHD", "PD"], "max": 0.1}},
     records(phd=(30.0, 31.0), pd=(20.0, 40.0)), records(phd=(30.0, 33.0), pd=(20.0, 40.0))),
    ({"metric": "overshoot_pct", "where": {"controller": "PD"}, "monotonic": "increasing"},
     records(pd=(20.0, 40.0)), records(pd=(40.0, 40.0))),
    ({"stable": True}, records(settled=True), records(settled=False)),
    ({"stable": False}, records(settled=False), records(settled=True)),
    ({"metric": "overshoot_pct", "where": {"controller": "PHD", "inertia": 2.0}, "max": {"run": "A/PD/2"}},
     records(phd=(30.0, 30.5), pd=(20.0, 40.0)), records(phd=(30.0, 41.0), pd=(20.0, 40.0))),
])
def test_each_rule_passes_when_built_to_pass_and_fails_with_value_and_bound(entry, good, bad):
    passing = verdicts(entry, good)
    assert passing and statuses(passing) == ["PASS"] * len(passing), passing
    failing = [v for v in verdicts(entry, bad) if v.status == "FAIL"]
    assert failing, verdicts(entry, bad)
    for v in failing:
        assert f"{v.value:.6g}" in v.message and v.bound in v.message, v


def test_near_predicted_uses_the_closed_form_of_each_run():
    pd = records()[2:]
    v = verdicts({"metric": "overshoot_pct", "where": {"controller": "PD"}, "near": "predicted", "tol": 0.01},
                 records(pd=(pd_overshoot_pct(0.25), pd_overshoot_pct(0.25 / math.sqrt(2.0)))))
    assert statuses(v) == ["PASS", "PASS"] and pd[1].predicted["overshoot_pct"] == pytest.approx(56.88, abs=0.01)


def test_converged_compares_with_the_run_at_half_the_step():
    entry = {"metric": "overshoot_pct", "where": {"controller": "PHD"}, "converged": 0.05}
    assert statuses(verdicts(entry, records(phd=(30.0, 30.5)), records(phd=(30.04, 30.46)))) == ["PASS", "PASS"]
    failed = verdicts(entry, records(phd=(30.0, 30.5)), records(phd=(30.06, 30.5)))
    assert statuses(failed) == ["FAIL", "PASS"] and "0.06" in failed[0].message and "< 0.05" in failed[0].message


def test_hosts_agree_compares_each_host_with_the_master_on_jacobi_steps():
    entry = {"metric": "overshoot_pct", "where": {"controller": "PHD"}, "hosts_agree": 1e-9}
    reference = {("s.yaml", "base", "reference"): records(), ("s.yaml", "base", "ecos"): records(host="ecos")}
    assert statuses(verdicts(entry, hosts=("master", "ecos"), extra=reference)) == ["PASS", "PASS"]
    reference["s.yaml", "base", "ecos"] = records(host="ecos", shift=2e-9)
    failed = verdicts(entry, hosts=("master", "ecos"), extra=reference)
    assert statuses(failed) == ["FAIL", "FAIL"] and "2e-09" in failed[0].message and failed[0].host == "ecos"
    assert statuses(verdicts(entry)) == ["SKIP", "SKIP"]  # one host: nothing to compare, and it says so


def test_a_run_without_a_value_fails_instead_of_passing():
    base = records()
    base[0].metrics["overshoot_pct"] = None
    v = verdicts({"metric": "overshoot_pct", "where": {"controller": "PHD"}, "max": 100.0}, base)
    assert statuses(v) == ["FAIL", "PASS"]


@pytest.mark.parametrize("entry,message", [
    ({"metric": "overshot_pct", "max": 1.0}, "'overshot_pct' is not a metric of a step scenario (did you mean "
                                             "'overshoot_pct'?)"),
    ({"metric": "overshoot_pct", "maxx": 1.0}, "expect[0].maxx: is not an expectation key (did you mean 'max'?)"),
    ({"metric": "overshoot_pct", "where": {"controler": "PHD"}, "max": 1.0}, "did you mean 'controller'?"),
    ({"metric": "overshoot_pct", "where": {"controller": "PHX"}, "max": 1.0}, "no run has controller = 'PHX'"),
    ({"metric": "overshoot_pct", "near": "predicted"}, "needs exactly one of tol (absolute) or rtol"),
    ({"metric": "peak_time_s", "near": "predicted", "tol": 1.0}, "'peak_time_s' of a step scenario has no closed"),
    ({"metric": "overshoot_pct", "near": "predictd", "tol": 1.0}, "did you mean 'predicted'?"),
    ({"metric": "overshoot_pct", "min": 3.0, "max": "big"}, "expect[0].max: must be a number or {run: NAME}"),
    ({"metric": "overshoot_pct", "converged": -1.0}, "expect[0].converged: must be > 0, found -1.0"),
    ({"metric": "overshoot_pct", "monotonic": "up"}, "must be increasing or decreasing, found 'up'"),
    ({"metric": "overshoot_pct", "spread": {"max": 1.0, "min": 2.0}}, "min = 2.0 is above max = 1.0"),
    ({"metric": "overshoot_pct", "max": {"run": "A/PD/3"}}, "no run named 'A/PD/3'"),
    ({"metric": "overshoot_pct"}, "states no rule"),
    ({"max": 1.0}, "expect[0].metric: is missing"),
    ({"stable": "yes"}, "expect[0].stable: must be true or false, found 'yes'"),
])
def test_bad_entries_are_refused_in_one_line_naming_file_key_and_value(entry, message):
    with pytest.raises(ExpectationError) as caught:
        read_expectations({**SCENARIO, "expect": [entry]}, "s.yaml")
    text = str(caught.value)
    assert text.startswith("s.yaml: ") and message in text and "\n" not in text, text


def test_a_scenario_file_with_a_bad_expectation_is_refused_by_the_loader(tmp_path):
    from cosim.errors import ScenarioError
    from cosim.experiments.loader import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({**SCENARIO, "expect": [{"metric": "overshoot_pct", "mx": 1}]}))
    with pytest.raises(ScenarioError, match=r"s\.yaml: expect\[0\]\.mx: is not an expectation key"):
        load_scenario(path)


# The commonly used JUnit schema (Jenkins' junit-10.xsd, as GitHub, GitLab and Jenkins readers take it), written
# out here with the counts typed: what a strict reader accepts.
JUNIT_XSD = b"""<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema">
 <xs:element name="failure"><xs:complexType mixed="true">
  <xs:attribute name="type" type="xs:string"/><xs:attribute name="message" type="xs:string"/></xs:complexType>
 </xs:element>
 <xs:element name="error"><xs:complexType mixed="true">
  <xs:attribute name="type" type="xs:string"/><xs:attribute name="message" type="xs:string"/></xs:complexType>
 </xs:element>
 <xs:element name="skipped"><xs:complexType mixed="true">
  <xs:attribute name="message" type="xs:string"/></xs:complexType></xs:element>
 <xs:element name="testcase"><xs:complexType><xs:sequence>
   <xs:element ref="skipped" minOccurs="0"/><xs:element ref="error" minOccurs="0" maxOccurs="unbounded"/>
   <xs:element ref="failure" minOccurs="0" maxOccurs="unbounded"/></xs:sequence>
  <xs:attribute name="name" type="xs:string" use="required"/><xs:attribute name="assertions" type="xs:string"/>
  <xs:attribute name="time" type="xs:decimal"/><xs:attribute name="classname" type="xs:string"/>
  <xs:attribute name="status" type="xs:string"/></xs:complexType></xs:element>
 <xs:element name="testsuite"><xs:complexType><xs:sequence>
   <xs:element ref="testcase" minOccurs="0" maxOccurs="unbounded"/></xs:sequence>
  <xs:attribute name="name" type="xs:string" use="required"/>
  <xs:attribute name="tests" type="xs:nonNegativeInteger" use="required"/>
  <xs:attribute name="failures" type="xs:nonNegativeInteger"/><xs:attribute name="errors" type="xs:nonNegativeInteger"/>
  <xs:attribute name="skipped" type="xs:nonNegativeInteger"/><xs:attribute name="disabled" type="xs:nonNegativeInteger"/>
  <xs:attribute name="time" type="xs:decimal"/><xs:attribute name="timestamp" type="xs:dateTime"/>
  <xs:attribute name="hostname" type="xs:string"/><xs:attribute name="id" type="xs:string"/>
  <xs:attribute name="package" type="xs:string"/></xs:complexType></xs:element>
 <xs:element name="testsuites"><xs:complexType><xs:sequence>
   <xs:element ref="testsuite" minOccurs="0" maxOccurs="unbounded"/></xs:sequence>
  <xs:attribute name="name" type="xs:string"/><xs:attribute name="time" type="xs:decimal"/>
  <xs:attribute name="tests" type="xs:nonNegativeInteger"/><xs:attribute name="failures" type="xs:nonNegativeInteger"/>
  <xs:attribute name="disabled" type="xs:nonNegativeInteger"/><xs:attribute name="errors" type="xs:nonNegativeInteger"/>
  <xs:attribute name="skipped" type="xs:nonNegativeInteger"/></xs:complexType></xs:element>
</xs:schema>"""


def test_junit_report_is_well_formed_with_the_counts_of_its_verdicts():
    entries = [{"metric": "overshoot_pct", "where": {"controller": "PHD"}, "max": 30.2, "name": "phd below"},
               {"metric": "overshoot_pct", "where": {"controller": "PD"}, "min": 10.0, "name": "pd above"},
               {"metric": "overshoot_pct", "hosts_agree": 1e-9, "where": {"inertia": 1.0}}]
    expectations = read_expectations({**SCENARIO, "expect": entries}, "s.yaml")
    vs = evaluate(expectations, {("s.yaml", "base", "master"): records()}, ("master",))
    assert statuses(vs) == ["PASS", "FAIL", "PASS", "PASS", "SKIP", "SKIP"]
    root = etree.fromstring(junit_xml(vs, {"s.yaml": 1.5}))
    assert root.tag == "testsuites"
    assert (root.get("tests"), root.get("failures"), root.get("errors"), root.get("skipped")) == ("6", "1", "0", "2")
    (suite,) = root.findall("testsuite")
    assert {k: suite.get(k) for k in ("name", "tests", "failures", "errors", "skipped", "time")} == \
        {"name": "S", "tests": "6", "failures": "1", "errors": "0", "skipped": "2", "time": "1.500"}
    assert suite.get("timestamp") and suite.get("hostname")
    cases = suite.findall("testcase")
    assert len(cases) == 6 and all(c.get("classname") and c.get("name") and c.get("time") for c in cases)
    (failure,) = suite.findall("testcase/failure")
    assert failure.getparent().get("classname") == "S.A/PHD/2" and failure.getparent().get("name") == "phd below"
    assert "30.5" in failure.get("message") and "[-inf, 30.2]" in failure.get("message")
    assert len(suite.findall("testcase/skipped")) == 2
    assert etree.XMLSchema(etree.fromstring(JUNIT_XSD)).validate(root)  # nothing outside the common schema
    text = markdown(vs, 1.5)
    assert "5 passed" not in text and "3 passed, 1 failed, 2 skipped of 6" in text
    assert text.index("FAIL") < text.index("PASS")  # failures first
