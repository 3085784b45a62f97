"""Large expressions cost time linear in their size, or are refused at once in one line naming the size and the
limit (over 10,000 characters or 2,000 tree nodes: 80 kB of names never finished before); deep nesting, huge
integers and recursion are one-line ExpressionErrors. Each limit has a contrast inside it whose value is the
closed form."""
from __future__ import annotations

import time

import numpy as np
import pytest

from cosim.sweep import expressions
from cosim.sweep.expressions import MAX_CHARACTERS, MAX_NODES, ExpressionError, evaluate, parse_expression


def sum_of(names: int) -> str:
    return "max(" + "+".join(f"c.v{i}" for i in range(names)) + ")"


def record(names: int) -> np.ndarray:
    fields = [("time", float)] + [(f"c.v{i}", float) for i in range(names)]
    rows = np.zeros(3, dtype=fields)
    rows["time"] = [0.0, 1.0, 2.0]
    for i in range(names):
        rows[f"c.v{i}"] = [i, 2 * i, 3 * i]  # max over time of sum_i (k i) = 3 * n (n - 1) / 2
    return rows


def test_an_expression_of_300_names_is_checked_quickly_and_evaluates_to_the_closed_form():
    n = 300
    expressions._parsed.cache_clear()  # timed: the check itself, not a tree kept by an earlier test
    started = time.perf_counter()
    tree = parse_expression(sum_of(n))
    assert time.perf_counter() - started < 1.0
    assert evaluate(tree, record(n)) == 3 * n * (n - 1) / 2


@pytest.mark.parametrize("text, words", [
    ("x" * (MAX_CHARACTERS + 1), [f"{MAX_CHARACTERS + 1} characters", f"limit of {MAX_CHARACTERS}"]),
    (sum_of(1200), ["parts", f"limit of {MAX_NODES}"]),
    ("-" * 5000 + "c.x", ["5003 characters", "nested too deeply"]),
    ("max(c.x)*" + "9" * 5000, ["4300 digits"]),
    ("max(c.x) * 10 ** 10 ** 10", ["cannot be computed"]),
    ("(" * 250 + "max(c.x)" + ")" * 250, ["not an expression", "nested parentheses"]),
])
def test_a_large_or_deep_expression_is_refused_in_one_line_at_once(text, words):
    started = time.perf_counter()
    with pytest.raises(ExpressionError) as refused:
        parse_expression(text)
    assert time.perf_counter() - started < 1.0
    message = str(refused.value)
    assert "\n" not in message and len(message) < 400, message
    for word in words:
        assert word in message, message


@pytest.mark.parametrize("minus", [900, 901])
def test_deep_nesting_inside_the_limits_is_checked_and_evaluated(minus):
    """A chain of 900 unary minus: within every limit, it evaluates to max(c.x) (an even count) or -max(-c.x)."""
    rows = record(3)  # c.v2 = [2, 4, 6]
    value = evaluate(parse_expression("max(" + "-" * minus + "c.v2)"), rows)
    assert value == (6.0 if minus % 2 == 0 else -2.0)


def test_deeper_nesting_is_a_one_line_error_not_a_recursion_error():
    with pytest.raises(ExpressionError, match=f"parts .*limit of {MAX_NODES}"):
        parse_expression("max(" + "-" * 1100 + "c.x)")


def test_an_expression_that_is_not_text_is_refused():
    with pytest.raises(ExpressionError, match="not an expression"):
        parse_expression(5)


@pytest.mark.parametrize("size, refused", [(80_000, True), (2_000, False)])
def test_a_sweep_file_with_a_huge_expression_names_the_key_size_and_limit(tmp_path, size, refused):
    import yaml

    from cosim.errors import ScenarioError
    from cosim.experiments.loader import load_scenario
    from tests.sweep.test_sweep_values_are_checked_before_any_run import BASE

    names = "+".join("plant.q" for _ in range(size // 8))
    data = {**BASE, "expressions": {"peak": f"max({names})"}}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    started = time.perf_counter()
    if refused:
        with pytest.raises(ScenarioError) as caught:
            load_scenario(path)
        message = str(caught.value)
        assert "\n" not in message and "expressions.peak" in message and "sweep.yaml" in message, message
        assert f"limit of {MAX_CHARACTERS}" in message and len(message) < 400, message
    else:
        assert load_scenario(path)["expressions"]["peak"].startswith("max(plant.q+")
    assert time.perf_counter() - started < 5.0
