"""Scenario checks: `expect:` blocks in scenario files (spec), the runs they need in one or several hosts
(execute, hosts), verdicts (evaluate) and reports (reporters: table, JUnit XML, Markdown, JSON); `phd-cosim check`
is cosim/check_cli.py."""
from .evaluate import Verdict
from .runner import CheckReport, load_checks, run_checks
from .spec import Expectation, ExpectationError, read_expectations

__all__ = ["CheckReport", "Expectation", "ExpectationError", "Verdict", "load_checks", "read_expectations",
           "run_checks"]
