"""The project's layout rule, read from the source with ``ast`` (nothing is imported).

Data flows one way: ``labtools`` (lab data) and ``sph`` (engine) never import each other,
``data_schemas`` imports none of our packages, only ``pipelines`` joins lab and engine, nothing
outside ``pipelines`` imports it, and no verb module imports the console script ``pipelines.cli``
(which imports the verbs). Within each package the module imports form no cycle. Every import
counts, at any depth: module level, inside functions, under ``if TYPE_CHECKING``, in ``try``.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("labtools", "sph", "pipelines", "data_schemas")


def module_name(path: Path) -> str:
    """Dotted module name of a file under ROOT (a package's ``__init__.py`` is the package)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _files() -> dict[str, Path]:
    return {module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))
            if "__pycache__" not in p.parts}


FILES = _files()
MODULES = frozenset(FILES)


def imports(source: str, module: str, is_package: bool, modules=MODULES) -> list[tuple[str, int]]:
    """(imported module, line) for every import statement in ``source``, at any depth.

    ``from a import b`` imports ``a.b`` when that is a module of ours, else ``a``; relative imports
    are resolved against ``module`` (a package when ``is_package``).
    """
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = module.split(".") if is_package else module.split(".")[:-1]
                up = package[:len(package) - (node.level - 1)]
                base = ".".join(up + ([node.module] if node.module else []))
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.append((sub if sub in modules else base, node.lineno))
    return found


def _all_imports() -> dict[str, list[tuple[str, int]]]:
    return {m: imports(p.read_text(encoding="utf-8"), m, p.name == "__init__.py") for m, p in FILES.items()}


IMPORTS = _all_imports()


def _top(name: str) -> str:
    return name.split(".")[0]


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _offences(importers, forbidden) -> list[str]:
    """'file:line: module imports target' for each import by a module matching ``importers`` of a
    module under one of the ``forbidden`` prefixes."""
    return [f"{FILES[m].relative_to(ROOT)}:{line}: {m} imports {target}"
            for m, found in sorted(IMPORTS.items()) if importers(m)
            for target, line in found if any(_under(target, f) for f in forbidden)]


def test_the_scan_sees_every_package_and_local_imports():
    assert {_top(m) for m in MODULES} == set(PACKAGES)
    # function-local imports count: the process verb imports the lab pipeline inside run()
    assert "pipelines.lab" in {t for t, _ in IMPORTS["pipelines.verbs.process"]}
    src = "def f():\n    from . import b\n    from .c import d\n    if x:\n        import e.f\nfrom ..g import h\n"
    assert imports(src, "p.q.a", False, modules={"p.q.b", "p.g.h"}) == [
        ("p.g.h", 6), ("p.q.b", 2), ("p.q.c", 3), ("e.f", 5)]
    assert imports("from . import b\n", "p.q", True, modules={"p.q.b"}) == [("p.q.b", 1)]


@pytest.mark.parametrize("package, forbidden", [
    ("labtools", ("sph", "pipelines")),
    ("sph", ("labtools", "pipelines")),
    ("data_schemas", ("labtools", "sph", "pipelines")),
])
def test_package_imports_only_what_lies_upstream(package, forbidden):
    bad = _offences(lambda m: _top(m) == package, forbidden)
    assert not bad, f"{package} must not import {' or '.join(forbidden)}:\n" + "\n".join(bad)


def test_nothing_outside_pipelines_imports_pipelines():
    bad = _offences(lambda m: _top(m) != "pipelines", ("pipelines",))
    assert not bad, "only pipelines may import pipelines:\n" + "\n".join(bad)


def test_no_verb_imports_the_console_script():
    bad = _offences(lambda m: _under(m, "pipelines.verbs"), ("pipelines.cli",))
    assert not bad, "pipelines.cli imports the verbs, so no verb may import it:\n" + "\n".join(bad)


def _components(graph: dict[str, dict[str, int]]) -> list[set[str]]:
    """Strongly connected components of ``graph`` (Tarjan's algorithm)."""
    index, low, stack, on_stack, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            comps.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def _shortest_cycle(graph: dict[str, dict[str, int]], start: str, comp: set[str]) -> list[str]:
    """The shortest way from ``start`` back to it inside ``comp`` (breadth first), both ends given."""
    prev, frontier = {}, [start]
    while start not in prev:
        nxt = []
        for v in frontier:
            for w in sorted(graph.get(v, ())):
                if w in comp and w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    path = [start]
    while path[-1] != start or len(path) == 1:
        path.append(prev[path[-1]])
    return path[::-1]


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """Import cycles of ``graph`` (first module repeated at the end): in each strongly connected
    component with more than one module (or a self-loop), the shortest cycle through each of its
    modules, each cycle once, written from its smallest module."""
    found = set()
    for comp in _components(graph):
        if len(comp) == 1 and not any(v in graph.get(v, ()) for v in comp):
            continue
        for v in comp:
            c = _shortest_cycle(graph, v, comp)[:-1]
            i = c.index(min(c))
            found.add(tuple(c[i:] + c[:i] + [c[i]]))
    return sorted(list(c) for c in found)


def test_cycles_finds_a_cycle_and_ignores_a_chain():
    assert cycles({"a": {"b": 1}, "b": {"c": 2}, "c": {}}) == []
    assert cycles({"a": {"b": 1}, "b": {"c": 2}, "c": {"a": 3}, "d": {"a": 4}}) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"a": 1}}) == [["a", "a"]]
    # two cycles sharing a module (as sph.scene with soil_scene and coupling_scene): both reported
    assert cycles({"s": {"x": 1, "y": 2}, "x": {"s": 3}, "y": {"s": 4}}) == [["s", "x", "s"], ["s", "y", "s"]]


def intra_package_graph(package: str) -> dict[str, dict[str, int]]:
    """module → {module of the same package it imports: first line}, self-imports left out."""
    graph = {}
    for m, found in IMPORTS.items():
        if _top(m) != package:
            continue
        edges = graph.setdefault(m, {})
        for target, line in found:
            if target in MODULES and _top(target) == package and target != m:
                edges.setdefault(target, line)
    return graph


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycle_inside_a_package(package):
    graph = intra_package_graph(package)
    assert graph, f"no modules found in {package}"
    found = cycles(graph)

    def hops(cycle):
        return " -> ".join(cycle) + "  (" + ", ".join(
            f"{FILES[a].relative_to(ROOT)}:{graph[a][b]}" for a, b in zip(cycle, cycle[1:])) + ")"

    assert not found, f"import cycles in {package}:\n" + "\n".join(hops(c) for c in found)
