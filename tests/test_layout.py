"""The package's layout rules (issue #15): no module over 400 lines, no function over 80, no call
with more than 8 positional arguments, no import cycle inside the command line."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "vacfix"
FILES = sorted(SRC.rglob("*.py"))


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(SRC)) for p in FILES])
def test_module_function_and_call_sizes(path: Path) -> None:
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines <= 400, f"{path.name}: {lines} lines"
    for node in ast.walk(_tree(path)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = (node.end_lineno or node.lineno) - node.lineno + 1
            assert length <= 80, f"{path.name}:{node.lineno} {node.name}: {length} lines"
        if isinstance(node, ast.Call):
            positional = sum(not isinstance(a, ast.Starred) for a in node.args)
            assert positional <= 8, f"{path.name}:{node.lineno}: a call with {positional} positional arguments"


def _imports(path: Path, package: str) -> set[str]:
    """The vacfix.cli modules a cli module imports (anywhere in it, also inside functions)."""
    out = set()
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(package + "."):
            out.add(node.module.split(".")[2])
        elif isinstance(node, ast.ImportFrom) and node.module == package:
            out.update(a.name for a in node.names)
    return out


def test_no_import_cycle_in_the_command_line() -> None:
    cli = SRC / "cli"
    graph = {p.stem: _imports(p, "vacfix.cli") - {p.stem} for p in cli.glob("*.py") if p.stem != "__init__"}
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for dep in sorted(graph.get(m, ())):
            assert state.get(dep) != 1, "import cycle: " + " -> ".join([*path, m, dep])
            if dep not in state:
                visit(dep, [*path, m])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
