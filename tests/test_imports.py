"""The modules of memrl_core import one another without cycles.

Every ``import`` and ``from ... import`` statement counts, wherever it stands: at module level,
inside a function (a deferred import is still a dependency) or under ``if TYPE_CHECKING``. An
import names one module: ``from memrl_core.lengths import tasks`` depends on the module
``memrl_core.lengths.tasks``, ``from memrl_core.lengths import analyze`` on the package
``memrl_core.lengths`` (its ``__init__``). The parent packages that Python runs first are not
counted, or every module would depend on ``memrl_core/__init__.py``.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = "memrl_core"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE


def module_name(path: Path) -> str:
    """``memrl_core/lengths/exact.py`` -> ``memrl_core.lengths.exact`` (a package's
    ``__init__.py`` is the package itself)."""
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, modules: set[str]) -> set[str]:
    """The memrl_core modules that the file at ``path`` imports, anywhere in it."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # a relative import, from the package of this file
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                found.add(submodule if submodule in modules else base)
    return {m for m in found if m in modules and m != name}


def import_graph() -> dict[str, set[str]]:
    files = sorted(ROOT.rglob("*.py"))
    modules = {module_name(f) for f in files}
    return {module_name(f): imported_modules(f, modules) for f in files}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle ``[m1, m2, ..., m1]`` of the directed graph, or ``None`` if it has none."""
    done: set[str] = set()
    path: list[str] = []  # the modules on the current depth-first path, in order

    def visit(module: str) -> list[str] | None:
        if module in path:
            return path[path.index(module):] + [module]
        if module in done:
            return None
        path.append(module)
        for target in sorted(graph[module]):
            cycle = visit(target)
            if cycle is not None:
                return cycle
        path.pop()
        done.add(module)
        return None

    for module in sorted(graph):
        cycle = visit(module)
        if cycle is not None:
            return cycle
    return None


def all_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle for each group of modules that import one another (strongly connected)."""
    reach: dict[str, set[str]] = {}
    for start in graph:
        seen: set[str] = set()
        todo = [start]
        while todo:
            for target in graph[todo.pop()] - seen:
                seen.add(target)
                todo.append(target)
        reach[start] = seen
    groups = {frozenset(m for m in reach[start] if start in reach[m]) for start in graph}
    subgraphs = [{m: graph[m] & group for m in group} for group in groups if group]
    return sorted(find_cycle(sub) for sub in subgraphs)


def test_the_graph_sees_the_packages_imports() -> None:
    graph = import_graph()
    assert "memrl_core.lengths.model" in graph["memrl_core.lengths.exact"]
    assert "memrl_core.envs" in graph["memrl_core"]


def test_all_cycles_finds_each_cycle() -> None:
    assert all_cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    graph = {"a": {"b"}, "b": {"c", "d"}, "c": {"a"}, "d": {"e"}, "e": {"d"}}
    assert all_cycles(graph) == [["a", "b", "c", "a"], ["d", "e", "d"]]


def test_memrl_core_has_no_import_cycle() -> None:
    cycles = all_cycles(import_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)
