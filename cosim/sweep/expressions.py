"""Metrics written as expressions of recorded variables, e.g. `max(abs(ctrl.tau)) / 10` or
`integral(plant.tau_act * plant.qd)`: parsed into a small tree of allowed nodes and evaluated on the run's
record; nothing of the user's text is ever passed to eval."""
from __future__ import annotations

import ast
import functools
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
MAX_CHARACTERS = 10_000  # of one expression: a metric is a line, not a program
MAX_NODES = 2_000  # of its tree, so that checking and evaluating stay within Python's recursion limit


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 80 else repr(text[:60]) + f"... ({len(text)} characters)"


def parse_expression(text: str) -> ast.Expression:
    """The checked tree; ExpressionError says what is not allowed (only numbers, `component.variable` names,
    `time`, + - * / **, and the functions in FUNCTIONS), or that the text is longer than MAX_CHARACTERS or its
    tree larger than MAX_NODES. Linear in the size of the text, and paid once per text and process: the checked
    tree is kept (PARSED_KEPT of them), so a sweep's runs only evaluate (the tree is never changed by evaluation)."""
    if not isinstance(text, str):
        raise ExpressionError(f"{text!r} is not an expression (text)")
    return _parsed(text)


PARSED_KEPT = 256  # checked trees kept per process (most recently used), a few per sweep


@functools.lru_cache(maxsize=PARSED_KEPT)
def _parsed(text: str) -> ast.Expression:
    """parse_expression's work for one text (a refused text raises each time: errors are not kept)."""
    if len(text) > MAX_CHARACTERS:
        raise ExpressionError(f"{_shown(text)}: {len(text)} characters, more than the limit of {MAX_CHARACTERS} "
                              "for one expression")
    try:
        tree = ast.parse(text, mode="eval")
        return _checked(tree, text)
    except SyntaxError as error:
        raise ExpressionError(f"{_shown(text)} is not an expression: {error.msg}") from None
    except (RecursionError, MemoryError):
        raise ExpressionError(f"{_shown(text)}: nested too deeply to be checked") from None
    except ValueError as error:  # an integer literal of more than 4300 digits
        if isinstance(error, ExpressionError):
            raise
        raise ExpressionError(f"{_shown(text)}: {' '.join(str(error).split())}") from None


def _checked(tree: ast.Expression, text: str) -> ast.Expression:
    nodes = list(ast.walk(tree))
    if len(nodes) > MAX_NODES:
        raise ExpressionError(f"{_shown(text)}: {len(nodes)} parts (names, numbers, operators), more than the "
                              f"limit of {MAX_NODES} for one expression")
    text = _shown(text)
    for node in nodes:
        if isinstance(node, (ast.Expression, ast.Load, ast.operator, ast.unaryop)):
            if isinstance(node, ast.operator) and type(node) not in BINARY:
                raise ExpressionError(f"{text}: operator {type(node).__name__} is not allowed")
            if isinstance(node, ast.unaryop) and type(node) not in UNARY:
                raise ExpressionError(f"{text}: operator {type(node).__name__} is not allowed")
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                raise ExpressionError(f"{text}: only the functions {sorted(FUNCTIONS)} can be called")
            if len(node.args) != 1:
                raise ExpressionError(f"{text}: {node.func.id}() takes one argument")
        elif isinstance(node, ast.Attribute):
            if not isinstance(node.value, ast.Name):
                raise ExpressionError(f"{text}: names are component.variable")
        elif isinstance(node, ast.Name):
            pass  # a component (checked with its attribute), `time`, or a function (checked with its call)
        elif isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExpressionError(f"{text}: constant {node.value!r} is not a number")
        elif not isinstance(node, (ast.BinOp, ast.UnaryOp)):
            raise ExpressionError(f"{text}: {type(node).__name__} is not allowed")
    components = {id(n.value) for n in nodes if isinstance(n, ast.Attribute)}  # one pass, not one per name
    for node in nodes:
        if isinstance(node, ast.Name) and node.id not in FUNCTIONS and node.id != "time" and \
                id(node) not in components:
            raise ExpressionError(f"{text}: {node.id!r} is not `time` or a component.variable")
    calls = {id(n.func) for n in nodes if isinstance(n, ast.Call)}
    for node in nodes:
        if isinstance(node, ast.Name) and node.id in FUNCTIONS and id(node) not in calls:
            raise ExpressionError(f"{text}: {node.id} is a function: call it, e.g. {node.id}(plant.q)")
    if _is_series(tree.body):
        raise ExpressionError(f"{text} gives a series, not a number: reduce it with max, min, mean, rms, std, "
                              "final, initial or integral")
    _evaluate_constants(tree.body, text, _constant_nodes(tree.body))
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


def _constant_nodes(root) -> set[int]:
    """ids of the nodes made of numbers only (no name, no integral), found in one bottom-up pass."""
    order = [root]
    for node in order:  # breadth first: every child after its parent
        order.extend(node.args if isinstance(node, ast.Call) else
                     (c for c in ast.iter_child_nodes(node) if isinstance(c, ast.expr)))
    constant: set[int] = set()
    for node in reversed(order):
        if isinstance(node, ast.Constant):
            constant.add(id(node))
        elif isinstance(node, ast.BinOp):
            if id(node.left) in constant and id(node.right) in constant:
                constant.add(id(node))
        elif isinstance(node, ast.UnaryOp):
            if id(node.operand) in constant:
                constant.add(id(node))
        elif isinstance(node, ast.Call) and node.func.id != "integral" and all(id(a) in constant for a in node.args):
            constant.add(id(node))
    return constant


def _evaluate_constants(node, text: str, constant: set[int]) -> None:
    """Evaluate each largest subexpression made of numbers only, once, so that 1/0, 10 ** 10 ** 10, log(-1) or
    exp(exp(exp(100))) (NaN or infinite: every run's value would be, or be made of, a non-number) is refused here
    instead of failing every run."""
    if id(node) in constant:
        try:
            with np.errstate(all="ignore"):
                value = _eval(node, None)
            if isinstance(value, complex):  # Python's (-8.0) ** 0.5
                raise ValueError("the result is not a real number")
            if not np.isfinite(value):
                raise ValueError(f"it is {float(value)}, not a finite number")
        except (ZeroDivisionError, OverflowError, ValueError) as error:
            reason = error.args[-1] if error.args else type(error).__name__
            part = ast.unparse(node)
            part = part if len(part) <= 80 else f"{part[:60]}... ({len(part)} characters)"
            raise ExpressionError(f"{text}: {part} cannot be computed: {reason}") from None
        return
    for child in node.args if isinstance(node, ast.Call) else ast.iter_child_nodes(node):
        if isinstance(child, ast.expr):
            _evaluate_constants(child, text, constant)


def variables(tree: ast.Expression) -> set[str]:
    """The `component.variable` names the expression reads."""
    return {f"{n.value.id}.{n.attr}" for n in ast.walk(tree) if isinstance(n, ast.Attribute)}


def evaluate(tree: ast.Expression, record: np.ndarray) -> float:
    """The expression's value on a record (structured array with `time`); it must reduce to one number."""
    try:
        with np.errstate(all="ignore"):  # log(-1), 1/x at x = 0: NaN or inf is the answer, not a warning
            value = _eval(tree.body, record)
    except (RecursionError, MemoryError) as error:
        raise ExpressionError(f"the expression cannot be evaluated: {type(error).__name__}") from None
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
