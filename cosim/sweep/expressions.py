"""Metrics written as expressions of recorded variables, e.g. `max(abs(ctrl.tau)) / 10` or
`integral(plant.tau_act * plant.qd)`: parsed into a small tree of allowed nodes and evaluated on the run's
record; nothing of the user's text is ever passed to eval."""
from __future__ import annotations

import ast
import operator

import numpy as np


class ExpressionError(ValueError):
    """The expression uses something that is not allowed, or a variable that was not recorded."""


def _integral(t: np.ndarray, x: np.ndarray) -> float:
    return float(np.trapezoid(x, t)) if hasattr(np, "trapezoid") else float(np.trapz(x, t))


REDUCTIONS = {"max": np.max, "min": np.min, "mean": np.mean, "rms": lambda x: np.sqrt(np.mean(np.square(x))),
              "std": np.std, "final": lambda x: x[-1], "initial": lambda x: x[0]}
ELEMENTWISE = {"abs": np.abs, "sqrt": np.sqrt, "exp": np.exp, "log": np.log, "sin": np.sin, "cos": np.cos}
FUNCTIONS = set(REDUCTIONS) | set(ELEMENTWISE) | {"integral"}
BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
          ast.Pow: operator.pow}
UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


def parse_expression(text: str) -> ast.Expression:
    """The checked tree; ExpressionError says what is not allowed (only numbers, `component.variable` names,
    `time`, + - * / **, and the functions in FUNCTIONS)."""
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as error:
        raise ExpressionError(f"{text!r} is not an expression: {error.msg}") from None
    for node in ast.walk(tree):
        if isinstance(node, (ast.Expression, ast.Load, ast.operator, ast.unaryop)):
            if isinstance(node, ast.operator) and type(node) not in BINARY:
                raise ExpressionError(f"{text!r}: operator {type(node).__name__} is not allowed")
            if isinstance(node, ast.unaryop) and type(node) not in UNARY:
                raise ExpressionError(f"{text!r}: operator {type(node).__name__} is not allowed")
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                raise ExpressionError(f"{text!r}: only the functions {sorted(FUNCTIONS)} can be called")
            if len(node.args) != 1:
                raise ExpressionError(f"{text!r}: {node.func.id}() takes one argument")
        elif isinstance(node, ast.Attribute):
            if not isinstance(node.value, ast.Name):
                raise ExpressionError(f"{text!r}: names are component.variable")
        elif isinstance(node, ast.Name):
            pass  # a component (checked with its attribute), `time`, or a function (checked with its call)
        elif isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExpressionError(f"{text!r}: constant {node.value!r} is not a number")
        elif not isinstance(node, (ast.BinOp, ast.UnaryOp)):
            raise ExpressionError(f"{text!r}: {type(node).__name__} is not allowed")
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id not in FUNCTIONS and node.id != "time" and \
                not any(isinstance(p, ast.Attribute) and p.value is node for p in ast.walk(tree)):
            raise ExpressionError(f"{text!r}: {node.id!r} is not `time` or a component.variable")
    calls = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id in FUNCTIONS and id(node) not in calls:
            raise ExpressionError(f"{text!r}: {node.id} is a function: call it, e.g. {node.id}(plant.q)")
    if _is_series(tree.body):
        raise ExpressionError(f"{text!r} gives a series, not a number: reduce it with max, min, mean, rms, std, "
                              "final, initial or integral")
    _evaluate_constants(tree.body, text)
    return tree


def _is_series(node) -> bool:
    """Whether the node's value is a series (one value per recorded time) rather than one number: known from the
    tree alone, so an expression that cannot give a number is refused before any run."""
    if isinstance(node, ast.Constant):
        return False
    if isinstance(node, (ast.Attribute, ast.Name)):
        return True
    if isinstance(node, ast.BinOp):
        return _is_series(node.left) or _is_series(node.right)
    if isinstance(node, ast.UnaryOp):
        return _is_series(node.operand)
    return node.func.id in ELEMENTWISE and _is_series(node.args[0])


def _is_constant(node) -> bool:
    return not any(isinstance(n, (ast.Attribute, ast.Name)) and not (isinstance(n, ast.Name) and n.id in FUNCTIONS)
                   for n in ast.walk(node)) and not any(isinstance(n, ast.Call) and n.func.id == "integral"
                                                        for n in ast.walk(node))


def _evaluate_constants(node, text: str) -> None:
    """Evaluate each largest subexpression made of numbers only, once, so that 1/0 or 10 ** 10 ** 10 is refused
    here instead of failing every run; a NaN (log(-1)) is a legitimate answer and stays."""
    if _is_constant(node):
        try:
            with np.errstate(all="ignore"):
                value = _eval(node, None)
            if isinstance(value, complex):  # Python's (-8.0) ** 0.5
                raise ValueError("the result is not a real number")
        except (ZeroDivisionError, OverflowError, ValueError) as error:
            reason = error.args[-1] if error.args else type(error).__name__
            raise ExpressionError(f"{text!r}: {ast.unparse(node)} cannot be computed: {reason}") from None
        return
    for child in node.args if isinstance(node, ast.Call) else ast.iter_child_nodes(node):
        if isinstance(child, ast.expr):
            _evaluate_constants(child, text)


def variables(tree: ast.Expression) -> set[str]:
    """The `component.variable` names the expression reads."""
    return {f"{n.value.id}.{n.attr}" for n in ast.walk(tree) if isinstance(n, ast.Attribute)}


def evaluate(tree: ast.Expression, record: np.ndarray) -> float:
    """The expression's value on a record (structured array with `time`); it must reduce to one number."""
    with np.errstate(all="ignore"):  # log(-1), 1/x at x = 0: NaN or inf is the answer, not a warning
        value = _eval(tree.body, record)
    if np.ndim(value) != 0:
        raise ExpressionError("the expression gives a series, not a number: reduce it with max, mean, final, ...")
    return float(value)


def _eval(node, record):
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Attribute):
        name = f"{node.value.id}.{node.attr}"
        if name not in record.dtype.names:
            raise ExpressionError(f"{name} was not recorded")
        return np.asarray(record[name], dtype=np.float64)  # an Integer or Boolean column as numbers (no wrap-around)
    if isinstance(node, ast.Name):
        return record["time"]
    if isinstance(node, ast.BinOp):
        return BINARY[type(node.op)](_eval(node.left, record), _eval(node.right, record))
    if isinstance(node, ast.UnaryOp):
        return UNARY[type(node.op)](_eval(node.operand, record))
    name, argument = node.func.id, _eval(node.args[0], record)
    if name == "integral":
        return _integral(record["time"], np.broadcast_to(argument, record["time"].shape))
    if name in REDUCTIONS:
        return REDUCTIONS[name](np.asarray(argument))
    return ELEMENTWISE[name](argument)
