"""The shape of the package: no import cycles, modules of a readable size, one region interface.

An import cycle hidden behind an import inside a function still couples the two modules
both ways; the walk below counts every ``import`` statement of parmca, at module level
and inside functions, so that such a cycle fails here instead of at the first call.
"""
from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

import parmca

PACKAGE = Path(parmca.__file__).resolve().parent
#: lines above which a module must say at its top why it is not split
MAX_LINES = 600


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = name.split(".") if is_package else name.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph() -> dict:
    """``{module: {parmca modules it imports}}``, every import statement counted.

    Importing ``a.b.c`` also runs the ``__init__`` of ``a`` and ``a.b``; those edges are
    added unless the package is one the importer already lies in (Python has it then)."""
    mods = _modules()
    graph = {}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, is_pkg, node)
                names = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            else:
                continue
            for full in names:
                while full and full not in mods:
                    full = full.rpartition(".")[0]
                if not full.startswith("parmca"):
                    continue
                parts = full.split(".")
                for k in range(1, len(parts) + 1):
                    target = ".".join(parts[:k])
                    if target != name and not (name + ".").startswith(target + ".") and target in mods:
                        targets.add(target)
        graph[name] = targets
    return graph


def find_cycle(graph: dict):
    """One cycle of ``graph`` as a list of modules, or None."""
    state, stack = {}, []

    def visit(u):
        state[u] = 1
        stack.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return stack[stack.index(v):] + [v]
            if v not in state:
                found = visit(v)
                if found:
                    return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state:
            found = visit(u)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_parmca_has_no_import_cycle():
    graph = import_graph()
    assert "parmca.model" in graph and "parmca.geometry" in graph["parmca.model"]
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


@pytest.mark.parametrize("name", sorted(_modules()))
def test_modules_stay_small_or_say_why(name):
    path = _modules()[name]
    text = path.read_text()
    n = text.count("\n")
    if n > MAX_LINES:
        doc = ast.get_docstring(ast.parse(text)) or ""
        assert "Why one module" in doc, (f"{path.relative_to(PACKAGE.parent)} has {n} lines (> {MAX_LINES}): "
                                         "split it, or say at its top why not (a paragraph 'Why one module')")


def test_both_region_solvers_conform_to_the_protocol():
    from parmca.grid import GridSolver
    from parmca.mca import MCASolver
    from parmca.region import RegionSolver

    members = [m for m in vars(RegionSolver) if not m.startswith("_") and callable(getattr(RegionSolver, m))]
    assert len(members) >= 12
    for cls in (GridSolver, MCASolver):
        for m in members:
            assert callable(getattr(cls, m, None)), f"{cls.__name__} lacks {m}"
            want = list(inspect.signature(getattr(RegionSolver, m)).parameters)
            got = list(inspect.signature(getattr(cls, m)).parameters)
            assert got == want, f"{cls.__name__}.{m}{tuple(got)} differs from RegionSolver.{m}{tuple(want)}"
