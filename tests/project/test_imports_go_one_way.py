"""The layers of cosim import one way (import-linter's contracts in pyproject.toml, inner imports included) and no
two modules import each other, directly or round a cycle; each check is shown to fail on a package that breaks it."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("cosim", "fmu_src", "plants")


def lint_imports(folder: Path, config: Path) -> subprocess.CompletedProcess:
    command = [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; "
               "sys.exit(lint_imports_command())", "--config", str(config), "--no-cache"]
    return subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(folder)})


def import_cycles(*packages: str) -> list[list[str]]:
    """The strongly connected groups of more than one module in the import graph of `packages` (Tarjan)."""
    graph = grimp.build_graph(*packages, cache_dir=None)
    index, low, stack, on_stack, groups = {}, {}, [], set(), []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for imported in graph.find_modules_directly_imported_by(module):
            if imported not in index:
                visit(imported)
                low[module] = min(low[module], low[imported])
            elif imported in on_stack:
                low[module] = min(low[module], index[imported])
        if low[module] == index[module]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == module:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return groups


def write_package(folder: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def test_every_layer_imports_only_the_layers_below_it():
    done = lint_imports(ROOT, ROOT / "pyproject.toml")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-1000:]
    assert "BROKEN" not in done.stdout and done.stdout.count("KEPT") >= 3, done.stdout[-2000:]


def test_an_import_inside_a_function_that_goes_up_breaks_the_contract(tmp_path):
    write_package(tmp_path, {
        "layered/__init__.py": "",
        "layered/high.py": "VALUE = 1\n",
        "layered/low.py": "def f():\n    from layered import high\n    return high.VALUE\n",
        "contract.toml": '[tool.importlinter]\nroot_package = "layered"\n\n[[tool.importlinter.contracts]]\n'
                         'name = "one way"\ntype = "layers"\nlayers = ["layered.high", "layered.low"]\n',
    })
    done = lint_imports(tmp_path, tmp_path / "contract.toml")
    assert done.returncode != 0 and "BROKEN" in done.stdout and "layered.low -> layered.high" in done.stdout, \
        done.stdout[-2000:]


def test_no_module_imports_another_round_a_cycle(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT))
    assert import_cycles(*PACKAGES) == []


def test_a_cycle_held_together_by_an_import_inside_a_function_is_found(tmp_path, monkeypatch):
    write_package(tmp_path, {
        "cyclic/__init__.py": "",
        "cyclic/a.py": "from cyclic import b\n",
        "cyclic/b.py": "def f():\n    from cyclic import a\n    return a\n",
        "cyclic/c.py": "from cyclic import a\n",
    })
    monkeypatch.syspath_prepend(str(tmp_path))
    assert import_cycles("cyclic") == [["cyclic.a", "cyclic.b"]]
