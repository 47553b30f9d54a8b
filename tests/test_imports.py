"""The import graph of the package and of ``benches/``, read from the source with :mod:`ast`: no cycle, the report's
leaves import nothing from their siblings, and no module reaches for another's private names (issue 20).

Module-level imports only, those under ``if TYPE_CHECKING:`` included (a circle of type imports is still a
circle to a reader); imports inside functions are deferred on purpose and left out."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Dict, Iterator, List, Set, Tuple

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "python" / "nnftsmc"
BENCHES = ROOT / "benches"


def modules(root: Path, prefix: Tuple[str, ...]) -> Dict[str, Tuple[Path, bool]]:
    """Every module below ``root`` by dotted name, with its file and whether it is a package's ``__init__``; a
    compiled module counts by its stub (``_nnftsmc.pyi``)."""
    out: Dict[str, Tuple[Path, bool]] = {}
    for path in sorted(root.rglob("*.py")):
        parts = (*prefix, *path.relative_to(root).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    for path in sorted(root.rglob("*.pyi")):
        out.setdefault(".".join((*prefix, *path.relative_to(root).with_suffix("").parts)), (path, False))
    return out


def module_level(tree: ast.Module) -> Iterator[ast.stmt]:
    """The statements that run on import: the module's body and what its ``if``/``try`` blocks hold."""
    for node in tree.body:
        if isinstance(node, (ast.If, ast.Try)):
            yield from (n for n in ast.walk(node) if isinstance(n, ast.stmt))
        else:
            yield node


def resolve(name: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute name of what a ``from … import`` names (its ``module`` part)."""
    if not node.level:
        return node.module or ""
    base = name.split(".") if is_package else name.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + (node.module.split(".") if node.module else []))


def imports(mods: Dict[str, Tuple[Path, bool]]) -> Dict[str, Set[str]]:
    """Who imports whom. ``from p import m`` is an edge to the module ``p.m`` when there is one, else to ``p``."""
    graph: Dict[str, Set[str]] = {m: set() for m in mods}
    for name, (path, is_package) in mods.items():
        for node in module_level(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                graph[name].update(a.name for a in node.names if a.name in mods)
            elif isinstance(node, ast.ImportFrom):
                target = resolve(name, is_package, node)
                if target in mods:
                    graph[name].update(f"{target}.{a.name}" if f"{target}.{a.name}" in mods else target for a in node.names)
    return graph


def cycles(graph: Dict[str, Set[str]]) -> List[List[str]]:
    """The strongly connected components with more than one module (or a module importing itself): Tarjan's."""
    index: Dict[str, int] = {}
    low: Dict[str, int] = {}
    stack: List[str] = []
    found: List[List[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


PACKAGE_MODULES = modules(PACKAGE, ("nnftsmc",))
BENCH_MODULES = modules(BENCHES, ())


def test_the_graph_sees_the_imports() -> None:
    graph = imports(PACKAGE_MODULES)
    assert "nnftsmc.report.model" in graph["nnftsmc.report.run"]
    assert "nnftsmc._nnftsmc" in graph["nnftsmc.simulation"]
    assert "nnftsmc.scenarios" in graph["nnftsmc.report.model"]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


@pytest.mark.parametrize("mods", [PACKAGE_MODULES, BENCH_MODULES], ids=["nnftsmc", "benches"])
def test_no_import_cycle(mods: Dict[str, Tuple[Path, bool]]) -> None:
    assert cycles(imports(mods)) == []


@pytest.mark.parametrize("leaf", ["constants", "model", "formatting"])
def test_the_reports_leaves_import_nothing_from_their_siblings(leaf: str) -> None:
    siblings = {m for m in imports(PACKAGE_MODULES)[f"nnftsmc.report.{leaf}"] if m.startswith("nnftsmc.report")}
    assert siblings == set()


def test_no_section_imports_the_flying_or_the_page() -> None:
    graph = imports(PACKAGE_MODULES)
    top = {"nnftsmc.report", "nnftsmc.report.run", "nnftsmc.report.page", "nnftsmc.report.golden_record"}
    for name, targets in graph.items():
        if name.startswith("nnftsmc.report.") and name not in top:
            assert not targets & top, name


def private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__") and name != "_nnftsmc"


def private_uses(mods: Dict[str, Tuple[Path, bool]]) -> List[str]:
    """Where a module takes an underscore name out of another module of the tree: ``from m import _x`` or
    ``m._x`` on a module it imported. The compiled module ``_nnftsmc`` is the package's own and not counted."""
    found = []
    for name, (path, is_package) in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        bound: Dict[str, str] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = resolve(name, is_package, node)
                for a in node.names:
                    if f"{target}.{a.name}" in mods:
                        bound[a.asname or a.name] = f"{target}.{a.name}"
                    elif target in mods and private(a.name):
                        found.append(f"{name}: from {target} import {a.name}")
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods and a.asname:
                        bound[a.asname] = a.name
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in bound
                and private(node.attr)
            ):
                found.append(f"{name}: {bound[node.value.id]}.{node.attr}")
    return sorted(set(found))


@pytest.mark.parametrize("mods", [PACKAGE_MODULES, BENCH_MODULES], ids=["nnftsmc", "benches"])
def test_no_module_uses_another_modules_private_names(mods: Dict[str, Tuple[Path, bool]]) -> None:
    assert private_uses(mods) == []
