"""The package's structure: no import circles among its modules (imports inside functions and
under ``TYPE_CHECKING`` count too), and the loop module is wiring only."""

from __future__ import annotations

import ast
from pathlib import Path

import shipland

PACKAGE = Path(shipland.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports anywhere in its source."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            graph[name].update(t for t in targets if t in modules and t != name)
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    cycles, done, path = [], set(), []

    def visit(node: str) -> None:
        if node in path:
            cycles.append(path[path.index(node):] + [node])
            return
        if node in done:
            return
        path.append(node)
        for target in sorted(graph[node]):
            visit(target)
        path.pop()
        done.add(node)

    for node in sorted(graph):
        visit(node)
    return cycles


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles():
    assert find_cycles(import_graph()) == []


def test_closed_loop_module_is_wiring():
    """closed_loop_rates calls blocks and holds no arithmetic of its own."""
    source = (PACKAGE / "sim" / "closed_loop.py").read_text()
    tree = ast.parse(source)
    rates = next(n for n in tree.body if isinstance(n, ast.FunctionDef)
                 and n.name == "closed_loop_rates")
    assert not [n for n in ast.walk(rates) if isinstance(n, ast.BinOp | ast.AugAssign)]
    body = [n for n in rates.body if not isinstance(n, ast.Expr)
            or not isinstance(n.value, ast.Constant)]
    assert len(body) <= 20
