"""Every file from others is read through its one hardened reader: YAML through cosim/formats/yaml_files.py, zip
archives through cosim/platform/safe_zip.py, model descriptions through cosim/platform/model_description.py, XML
through cosim/platform/safe_xml.py, .npz through cosim/platform/npz_files.py, CSV through
cosim/platform/csv_rows.py. The scan reads the syntax tree of every module (so comments and strings do not count,
and `import yaml as y; y.load` does), and is shown to fire on a module that breaks each rule."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# (module attribute called, the one module allowed to call it)
RULES = {
    ("yaml", "load"): "cosim/formats/yaml_files.py", ("yaml", "safe_load"): "cosim/formats/yaml_files.py",
    ("yaml", "full_load"): "cosim/formats/yaml_files.py", ("yaml", "unsafe_load"): "cosim/formats/yaml_files.py",
    ("yaml", "load_all"): "cosim/formats/yaml_files.py", ("yaml", "safe_load_all"): "cosim/formats/yaml_files.py",
    ("zipfile", "ZipFile"): "cosim/platform/safe_zip.py",
    ("fmpy", "read_model_description"): "cosim/platform/model_description.py",
    ("fmpy.model_description", "read_model_description"): "cosim/platform/model_description.py",
    ("lxml.etree", "parse"): "cosim/platform/safe_xml.py", ("lxml.etree", "fromstring"): "cosim/platform/safe_xml.py",
    ("lxml.etree", "XML"): "cosim/platform/safe_xml.py", ("lxml.etree", "iterparse"): "cosim/platform/safe_xml.py",
    ("xml.etree.ElementTree", "parse"): "cosim/platform/safe_xml.py",
    ("xml.etree.ElementTree", "fromstring"): "cosim/platform/safe_xml.py",
    ("xml.etree.ElementTree", "iterparse"): "cosim/platform/safe_xml.py",
    ("xml.etree.ElementTree", "XML"): "cosim/platform/safe_xml.py",
    ("xml.dom.minidom", "parse"): "cosim/platform/safe_xml.py",
    ("xml.dom.minidom", "parseString"): "cosim/platform/safe_xml.py",
    ("numpy", "load"): "cosim/platform/npz_files.py",
    ("csv", "reader"): "cosim/platform/csv_rows.py", ("csv", "DictReader"): "cosim/platform/csv_rows.py",
}
# A call the rule allows elsewhere, and why: each must still be found, so a stale entry fails too.
ALLOWED = {
    ("cosim/fmus/native_build.py", "xml.etree.ElementTree.fromstring"):
        "parses the text model_description_xml returned, already checked by safe_xml",
}
WRITE_MODES = {"w", "a", "x"}


def _modules_of_names(tree: ast.AST) -> dict[str, str]:
    """local name -> the module (or module.attribute) it stands for, from the module's imports."""
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                names[alias.asname or alias.name.split(".")[0]] = alias.name if alias.asname else \
                    alias.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module:
            for alias in node.names:
                names[alias.asname or alias.name] = f"{node.module}.{alias.name}"
    return names


def _dotted(node) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


def _is_write(call: ast.Call) -> bool:
    """zipfile.ZipFile(f, "w") and mode="w": writing our own archive, not reading one from others."""
    modes = [a for a in call.args[1:2]] + [k.value for k in call.keywords if k.arg == "mode"]
    return any(isinstance(m, ast.Constant) and m.value in WRITE_MODES for m in modes)


def direct_reads(source: str) -> list[tuple[int, str]]:
    """(line, what) for each call of a reader that RULES reserves for its one module."""
    tree = ast.parse(source)
    imported = _modules_of_names(tree)
    wanted = {f"{module}.{name}" for module, name in RULES}
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        dotted = _dotted(node.func)
        if dotted is None:
            continue
        head, _, rest = dotted.partition(".")
        full = imported.get(head, head) + (f".{rest}" if rest else "")
        full = full.replace("np.", "numpy.", 1) if full.startswith("np.") else full
        if full in wanted and not (full == "zipfile.ZipFile" and _is_write(node)):
            found.append((node.lineno, full))
    return found


def _owner(what: str) -> str:
    module, _, name = what.rpartition(".")
    return RULES[(module, name)]


def violations(root: Path) -> tuple[list[str], set]:
    problems, used = [], set()
    for path in sorted((root / "cosim").rglob("*.py")):
        relative = path.relative_to(root).as_posix()
        for line, what in direct_reads(path.read_text(encoding="utf-8")):
            if relative == _owner(what):
                continue
            if (relative, what) in ALLOWED:
                used.add((relative, what))
                continue
            problems.append(f"{relative}:{line}: {what} (use {_owner(what)})")
    return problems, used


def test_every_file_from_others_is_read_through_its_one_reader():
    problems, used = violations(ROOT)
    assert problems == []
    assert used == set(ALLOWED), f"stale ALLOWED entries: {set(ALLOWED) - used}"


@pytest.mark.parametrize("source, expected", [
    ("import yaml\nyaml.safe_load(open('x'))\n", "yaml.safe_load"),
    ("import yaml as y\ny.load('a: 1', Loader=y.SafeLoader)\n", "yaml.load"),
    ("from yaml import safe_load\nsafe_load('a')\n", "yaml.safe_load"),
    ("import zipfile\nzipfile.ZipFile('x.fmu')\n", "zipfile.ZipFile"),
    ("from zipfile import ZipFile\nZipFile('x.fmu', mode='r')\n", "zipfile.ZipFile"),
    ("from fmpy import read_model_description\nread_model_description('x.fmu')\n", "fmpy.read_model_description"),
    ("import fmpy\nfmpy.read_model_description('x.fmu')\n", "fmpy.read_model_description"),
    ("from lxml import etree\netree.fromstring(b'<a/>')\n", "lxml.etree.fromstring"),
    ("from xml.etree import ElementTree\nElementTree.parse('a.xml')\n", "xml.etree.ElementTree.parse"),
    ("import xml.etree.ElementTree as ET\nET.iterparse('a.xml')\n", "xml.etree.ElementTree.iterparse"),
    ("import numpy as np\nnp.load('a.npz')\n", "numpy.load"),
    ("import csv\ncsv.reader(open('a.csv'))\n", "csv.reader"),
])
def test_the_scan_finds_a_direct_read(source, expected):
    assert [what for _, what in direct_reads(source)] == [expected]


@pytest.mark.parametrize("source", [
    "import zipfile\nzipfile.ZipFile('out.zip', 'w')\n",  # writing our own archive
    "import zipfile\nzipfile.ZipFile(buffer, mode='w')\n",
    "# yaml.safe_load(x) in a comment\ntext = 'yaml.safe_load(x)'\n",
    "from cosim.formats.yaml_files import load_yaml_file\nload_yaml_file('x.yaml')\n",
    "import numpy as np\nnp.loadtxt('a.txt')\n",
])
def test_the_scan_leaves_writes_comments_and_the_readers_alone(source):
    assert direct_reads(source) == []


def test_a_module_that_reads_yaml_itself_breaks_the_rule(tmp_path):
    (tmp_path / "cosim" / "formats").mkdir(parents=True)
    (tmp_path / "cosim" / "formats" / "yaml_files.py").write_text("import yaml\nyaml.load('a')\n")
    (tmp_path / "cosim" / "rogue.py").write_text("import yaml\n\n\ndef f(p):\n    return yaml.safe_load(p)\n")
    problems, _ = violations(tmp_path)
    assert problems == ["cosim/rogue.py:5: yaml.safe_load (use cosim/formats/yaml_files.py)"]
