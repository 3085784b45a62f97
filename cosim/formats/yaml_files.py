"""YAML input files (scenarios, signals) read with YAML 1.2 numbers, and one-line messages for everything wrong.

PyYAML follows YAML 1.1, where `5e-1` and `1e3` are strings (a 1.1 float needs a dot); a user writing `time: 5e-1`
means the number, so unquoted YAML 1.2 floats are numbers here. Quoted text stays text and is refused where a
number is needed.
"""
from __future__ import annotations

import re
from pathlib import Path

import yaml

YAML12_FLOAT = re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                              |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)


MAX_NODES = 1_000_000  # values a document may expand to once its aliases are followed


class AliasBombError(yaml.YAMLError):
    """Aliases (*name) expand the document to more values than MAX_NODES, or refer to themselves."""


def _expanded_size(root) -> int:
    """How many nodes `root` stands for with every alias followed (shared nodes counted each time they are used),
    computed without expanding anything: a few bytes of `&a [*b, *b, ...]` can stand for billions."""
    sizes: dict[int, int] = {}
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes and not done:
            if sizes[id(node)] < 0:
                raise AliasBombError("an alias refers to the collection that contains it")
            continue
        children = ([c for pair in node.value for c in pair] if isinstance(node, yaml.MappingNode) else
                    node.value if isinstance(node, yaml.SequenceNode) else [])
        if done:
            sizes[id(node)] = min(1 + sum(sizes[id(c)] for c in children), MAX_NODES + 1)
            continue
        sizes[id(node)] = -1  # in progress
        stack.append((node, True))
        stack.extend((c, False) for c in children)
    return sizes[id(root)]


class Yaml12Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as 5e-1 and 1E3 as numbers, and refuses a document whose
    aliases expand it to more than MAX_NODES values (a "billion laughs" file) before building any of it."""

    def construct_document(self, node):
        if _expanded_size(node) > MAX_NODES:
            raise AliasBombError(f"its aliases (*name) expand it to more than {MAX_NODES} values")
        return super().construct_document(node)

    def construct_yaml_int(self, node):
        """An integer, or a one-line error at its place: Python refuses to read more than 4300 digits."""
        try:
            return super().construct_yaml_int(node)
        except ValueError:
            raise yaml.constructor.ConstructorError(None, None, f"an integer of {len(str(node.value))} characters "
                                                    "is too long to be a number", node.start_mark) from None


Yaml12Loader.add_constructor("tag:yaml.org,2002:int", Yaml12Loader.construct_yaml_int)
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:float", YAML12_FLOAT, list("-+0123456789."))


def one_line(text) -> str:
    return " ".join(str(text).split())


def load_yaml_file(path, error: type[Exception] = ValueError):
    """The file's data; `error` (one line: file, line and column where known, and the problem) if it cannot be
    read or is not YAML."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        hint = " (an SSP archive? run it with phd-cosim simulate)" if path.suffix.lower() == ".ssp" else ""
        raise error(f"{path}: is not a text (YAML) file{hint}") from None
    except OSError as problem:
        raise error(f"{path}: cannot be read: {problem.strerror or problem}") from None
    try:
        return yaml.load(text, Loader=Yaml12Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as problem:
        mark = problem.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        raise error(f"{path}: {where}not valid YAML: {one_line(problem.problem or problem)}") from None
    except yaml.YAMLError as problem:
        raise error(f"{path}: not valid YAML: {one_line(problem)}") from None
    except RecursionError:
        raise error(f"{path}: not valid YAML here: nested too deeply") from None
