"""A sweep's expressions are parsed and checked once per text and process (runs only evaluate the kept tree), and
keeping them changes neither values nor refusals."""
import numpy as np
import pytest

import cosim.sweep.expressions as expressions
from cosim.sweep.expressions import ExpressionError, evaluate, parse_expression


def test_one_text_is_checked_once_and_evaluates_like_a_fresh_tree(monkeypatch):
    checked = []
    original = expressions._checked
    monkeypatch.setattr(expressions, "_checked", lambda tree, text: checked.append(text) or original(tree, text))
    expressions._parsed.cache_clear()  # kept by an earlier test in this process, it would never be checked here
    text = "max(abs(p.tau * p.qd)) / 3 + integral(p.q) - 2 ** 0.5"
    record = np.zeros(5, dtype=[("time", float), ("p.tau", float), ("p.qd", float), ("p.q", np.int32)])
    record["time"] = np.arange(5) * 0.5
    values = []
    for run in range(50):  # 50 runs with other values each time
        record["p.tau"], record["p.qd"], record["p.q"] = run - 2.0, np.arange(5) - run, run
        values.append(evaluate(parse_expression(text), record))
    assert checked == [text]
    expected = [max(abs((run - 2.0) * (k - run)) for k in range(5)) / 3 + run * 2.0 - 2 ** 0.5 for run in range(50)]
    assert values == pytest.approx(expected, rel=1e-15, abs=1e-15)
    assert parse_expression(text) is parse_expression(text)


def test_a_refused_text_is_refused_every_time():
    for _ in range(3):
        with pytest.raises(ExpressionError, match="is not `time` or a component.variable"):
            parse_expression("max(q) + 1")
    with pytest.raises(ExpressionError, match="is not an expression"):
        parse_expression(["max(p.q)"])  # not text (and not hashable): refused, not a TypeError of the cache
