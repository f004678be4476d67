"""The package's structure, checked on its source: no import cycle (function-local and
type-only imports included), each concept builds itself, the figures read sweeps without the
runner, and no module tests a law's type name."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

SRC = Path(__file__).resolve().parents[1] / "src"


def _modules() -> dict[str, Path]:
    found = {}
    for path in (SRC / "robtrack").rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


def import_graph() -> set[tuple[str, str]]:
    """(importer, imported) for every robtrack module, counting imports inside functions and
    the type-only ones under ``if TYPE_CHECKING:`` (a cycle of annotations is a cycle of
    concepts too)."""
    modules = _modules()
    edges = set()
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*parts, *([node.module] if node.module else [])])
                # ``from package import module`` depends on that module
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                           for a in node.names]  # fmt: skip
            else:
                continue
            for target in targets:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != name:
                    edges.add((name, target))
    return edges


def cycles(edges: set[tuple[str, str]]) -> list[list[str]]:
    """The strongly connected components of more than one module."""
    names = sorted({n for edge in edges for n in edge})
    index = {n: i for i, n in enumerate(names)}
    rows = [index[a] for a, _ in edges]
    cols = [index[b] for _, b in edges]
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(names), len(names)))
    _, labels = connected_components(graph, directed=True, connection="strong")
    groups = [[n for n in names if labels[index[n]] == label] for label in set(labels)]
    return [group for group in groups if len(group) > 1]


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")}) == [["a", "b", "c"]]


def test_no_import_cycle_even_counting_function_local_imports():
    edges = import_graph()
    assert ("robtrack.simulation", "robtrack.compiled.kernel") in edges  # a function-local import
    assert cycles(edges) == []


def test_simulation_only_assembles():
    tree = ast.parse((SRC / "robtrack" / "simulation.py").read_text())
    built = {node.name for node in tree.body
             if isinstance(node, ast.FunctionDef) and node.name.startswith("build_")}  # fmt: skip
    assert built == {"build_system"}


def test_figures_read_sweeps_without_the_runner():
    imported = {b for a, b in import_graph() if a == "robtrack.plots"}
    assert not imported & {"robtrack.batch", "robtrack.sweep", "robtrack.experiment"}


def test_no_module_tests_a_law_by_its_type_name():
    from robtrack.controllers import CONTROLLERS

    found = []
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Compare):
                continue
            sides = [node.left, *node.comparators]
            typed = any(isinstance(s, ast.Attribute) and s.attr == "type" for s in sides)
            named = any(isinstance(s, ast.Constant) and s.value in CONTROLLERS for s in sides)
            if typed and named:
                found.append(f"{name}:{node.lineno}")
    assert found == []
