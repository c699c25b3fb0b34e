"""The package map holds: dependencies point one way and no modules import each other in a loop.

Read from the source with :mod:`ast` (nothing is imported), counting every import: at the
top of a module, inside a function (a lazy import is still a dependency) and under
``if TYPE_CHECKING:`` (a type-only loop is still a loop a reader has to untangle).

The layers, bottom to top: ``sim`` (the twin, and the small foundation every layer
shares: :mod:`sim.configs`, :mod:`sim.contract`, :mod:`sim.transforms`), then ``backend``,
then ``models`` (which may use the backend's store and rig), then ``studio`` (the CLI and
the browser UI, which may use everything). See the package map in README.md.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sim", "backend", "models", "studio")
#: what each top-level package may import (besides itself)
MAY_IMPORT = {
    "sim": set(),
    "backend": {"sim"},
    "models": {"backend", "sim"},
    "studio": {"backend", "models", "sim"},
}


def module_files(root: Path = ROOT) -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def imported_modules(name: str, path: Path, known: dict[str, Path]) -> Iterator[tuple[str, int]]:
    """(module of ours that ``name`` imports, line) for every import statement in it."""

    def resolve(dotted: str) -> str | None:
        while dotted and dotted not in known:
            dotted = dotted.rpartition(".")[0]
        return dotted or None

    is_package = path.name == "__init__.py"
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            # ``from pkg import sub`` may name a submodule: resolve the longest match
            targets = [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        for target in targets:
            if target.split(".")[0] in PACKAGES:
                found = resolve(target)
                if found is not None and found != name:
                    yield found, node.lineno


def import_graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """module -> {imported module: first line}"""
    known = module_files(root)
    graph: dict[str, dict[str, int]] = defaultdict(dict)
    for name, path in known.items():
        for target, line in imported_modules(name, path, known):
            graph[name].setdefault(target, line)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    nodes = set(graph) | {w for ws in graph.values() for w in ws}
    for start in sorted(nodes):
        if start in index:
            continue
        work = [(start, iter(sorted(graph.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        component.append(w)
                        if w == v:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
    return found


def unit(module: str) -> str:
    """The room a module sits in: its subpackage (``backend.rig``) or, for a module at the
    top of a package, itself (``backend.server``)."""
    return ".".join(module.split(".")[:2])


@pytest.fixture(scope="module")
def graph():
    return import_graph()


def test_no_package_imports_upward(graph):
    upward = [
        f"{path.relative_to(ROOT)}:{line} imports {target} ({src.split('.')[0]} may import "
        f"{sorted(MAY_IMPORT[src.split('.')[0]]) or 'only itself'})"
        for src, targets in graph.items()
        for target, line in targets.items()
        for path in [module_files()[src]]
        if target.split(".")[0] != src.split(".")[0]
        and target.split(".")[0] not in MAY_IMPORT[src.split(".")[0]]
    ]
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_no_two_rooms_import_each_other(graph):
    rooms: dict[str, set[str]] = defaultdict(set)
    for src, targets in graph.items():
        for target in targets:
            if unit(src) != unit(target):
                rooms[unit(src)].add(unit(target))
    loops = cycles(rooms)
    assert not loops, "subpackages or top modules that import each other in a loop: " + str(loops)


def test_no_modules_import_each_other(graph):
    loops = cycles({src: set(targets) for src, targets in graph.items()})
    assert not loops, "modules that import each other in a loop: " + str(loops)


def test_the_checker_sees_an_upward_import_and_a_loop(tmp_path):
    """The test above would fail: an upward import and a loop in a scratch tree are found."""
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "sim" / "a.py").write_text("from backend.b import thing\n")
    (tmp_path / "backend" / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from backend import c\n"
    )
    (tmp_path / "backend" / "c.py").write_text("def f():\n    from . import b\n")
    g = import_graph(tmp_path)
    assert "backend.b" in g["sim.a"]
    assert cycles({k: set(v) for k, v in g.items()}) == [["backend.b", "backend.c"]]
