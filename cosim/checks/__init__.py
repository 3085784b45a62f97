"""Scenario checks: `expect:` blocks in scenario files (spec), the runs they need in one or several hosts
(execute, hosts), verdicts (evaluate) and reports (reporters: table, JUnit XML, Markdown, JSON); `phd-cosim check`
is cosim/cli/check.py. Importing this package registers `kind: system` and the `expect:` checks with the scenario
loader (scenario_checks)."""
from cosim.checks import scenario_checks  # noqa: F401 - registers with cosim.experiments.loader
from cosim.checks.evaluate import Verdict
from cosim.checks.runner import CheckReport, load_checks, run_checks
from cosim.checks.spec import Expectation, ExpectationError, read_expectations

__all__ = ["CheckReport", "Expectation", "ExpectationError", "Verdict", "load_checks", "read_expectations",
           "run_checks"]
