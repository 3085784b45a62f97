"""YAML input files (scenarios, sweeps, systems, signals, check files) read with the YAML 1.2 core schema, at a
bounded size, and one-line messages for everything wrong.

PyYAML follows YAML 1.1, where `5e-1` is a string while `017` is octal 15, `0b11110` is 30, `1_000` is 1000,
`1:20` is 80 (base 60) and `yes`/`on` are true. Here only the YAML 1.2 core forms are resolved: integers
`[-+]?[0-9]+` (decimal: `017` is 17), `0o[0-7]+`, `0x[0-9a-fA-F]+`; floats with optional dot and exponent and
`.inf`/`.nan`; booleans `true`/`false` (also `True`, `TRUE`); null `~`/`null` or nothing. Every other plain
scalar (`yes`, `1_0`, `1:20`, `0b11`, dates) is a string, which the schema refuses where a number or a boolean is
needed. The file is read in chunks up to PHD_COSIM_YAML_MAX_MB (default 16 MB) and must be a file or a pipe.
"""
from __future__ import annotations

import re
from pathlib import Path

import yaml

from cosim.platform.bounded_read import read_bounded_bytes, size_limit_from_environment

YAML12_FLOAT = re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                              |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)
YAML12_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
YAML12_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
YAML12_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
MAX_MB_VARIABLE = "PHD_COSIM_YAML_MAX_MB"
DEFAULT_MAX_MB = 16  # [MB = 10**6 bytes]; a scenario is a few kB, a signals file with tables a few MB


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
    """SafeLoader with the YAML 1.2 core schema's scalars (see the module's docstring), that refuses a document whose
    aliases expand it to more than MAX_NODES values (a "billion laughs" file) before building any of it."""

    def construct_document(self, node):
        if _expanded_size(node) > MAX_NODES:
            raise AliasBombError(f"its aliases (*name) expand it to more than {MAX_NODES} values")
        return super().construct_document(node)

    def construct_yaml_int(self, node):
        """A YAML 1.2 core integer (decimal even with leading zeros, 0o octal, 0x hexadecimal), or a one-line error
        at its place: Python refuses to read more than 4300 digits."""
        text = self.construct_scalar(node)
        try:
            if text[:2] in ("0o", "0x"):
                return int(text[2:], 8 if text[1] == "o" else 16)
            return int(text, 10)
        except ValueError:
            problem = (f"an integer of {len(text)} characters is too long to be a number" if YAML12_INT.match(text)
                       else f"{text!r} is not a YAML 1.2 integer")  # an explicit !!int 0b11, say
            raise yaml.constructor.ConstructorError(None, None, problem, node.start_mark) from None


    def construct_yaml_bool(self, node):
        return self.construct_scalar(node).lower() == "true"


_CORE_TAGS = {f"tag:yaml.org,2002:{name}" for name in ("bool", "int", "float", "null", "timestamp")}
# PyYAML's 1.1 resolvers for these tags are dropped (merge `<<` and `=` stay); the 1.2 core ones replace them
Yaml12Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag not in _CORE_TAGS]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
Yaml12Loader.add_constructor("tag:yaml.org,2002:int", Yaml12Loader.construct_yaml_int)
Yaml12Loader.add_constructor("tag:yaml.org,2002:bool", Yaml12Loader.construct_yaml_bool)
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:bool", YAML12_BOOL, list("tTfF"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:int", YAML12_INT, list("-+0123456789"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:float", YAML12_FLOAT, list("-+0123456789."))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:null", YAML12_NULL, ["~", "n", "N", ""])


def one_line(text) -> str:
    return " ".join(str(text).split())


def load_yaml_file(path, error: type[Exception] = ValueError):
    """The file's data; `error` (one line: file, line and column where known, and the problem) if it cannot be
    read or is not YAML."""
    path = Path(path)
    try:
        data = read_bounded_bytes(path, size_limit_from_environment(MAX_MB_VARIABLE, DEFAULT_MAX_MB), kind="YAML file",
                                  limit_hint=f"set {MAX_MB_VARIABLE} to raise it if you trust this file")
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        hint = " (an SSP archive? run it with phd-cosim simulate)" if path.suffix.lower() == ".ssp" else ""
        raise error(f"{path}: is not a text (YAML) file{hint}") from None
    except ValueError as problem:
        raise error(str(problem)) from None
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
