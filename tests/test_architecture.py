"""The package's layout, as docs/architecture.md states it: no import circle, small modules, few at the top.

The import graph is read from the sources (every import, lazy ones inside
functions included), so a circle that only closes at run time still fails.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Source folder of each top-level package: the build maps analysis/ into hillmt_mj.analysis.
SOURCES = {"hillmt_mj": ROOT / "hillmt_mj", "hillmt_mj.analysis": ROOT / "analysis"}
MAX_LINES = 500
MAX_TOP_LEVEL_MODULES = 8


def _modules() -> dict[str, pathlib.Path]:
    found = {}
    for package, folder in SOURCES.items():
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join([package, *parts])] = path
    return found


MODULES = _modules()


def _imports(name: str, path: pathlib.Path) -> set[str]:
    """The package modules that module `name` imports, anywhere in its body."""
    out = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + [base])
                base = base.rstrip(".")
            # `from P import M` of a submodule M depends on M; of a name, on P itself.
            subs = [f"{base}.{alias.name}" for alias in node.names]
            targets = subs + ([base] if any(t not in MODULES for t in subs) else [])
        else:
            continue
        out |= {t for t in targets if t in MODULES and t != name}
    return out


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_reader_sees_a_lazy_import_circle():
    # The checker itself: a lazy import that closes a circle is found.
    graph = {"a": {"b"}, "b": set(), "c": {"a"}}
    assert _cycles(graph) == []
    graph["b"] = {"c"}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert "hillmt_mj.sim.runs" in GRAPH["hillmt_mj.cli.simulate"]  # imported inside cmd_simulate


def test_no_import_circle():
    assert _cycles(GRAPH) == []


def test_no_figure_module_reaches_a_study():
    # Figures draw saved tables with what a study passes in: a study imports its figures, never the
    # reverse, not even through another module.
    reached = {}
    for name in (n for n in GRAPH if n.startswith("hillmt_mj.analysis")):
        seen, todo = set(), [name]
        while todo:
            for target in GRAPH[todo.pop()] - seen:
                seen.add(target)
                todo.append(target)
        if studies := sorted(t for t in seen if t.startswith("hillmt_mj.studies")):
            reached[name] = studies
    assert reached == {}


def test_nothing_below_the_public_face_imports_it():
    # hillmt_mj/__init__ is the public face, at the top: a module under it that
    # imports it closes a circle through whatever the face imports.
    below = {name for name, targets in GRAPH.items() if "hillmt_mj" in targets}
    assert below <= {"hillmt_mj.studies.frog.frog"}, below  # the frog is built as a user would


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_is_over_500_lines(name):
    n = len(MODULES[name].read_text().splitlines())
    assert n <= MAX_LINES, f"{name}: {n} lines"


def test_at_most_eight_modules_at_the_top_level():
    top = sorted(p.name for p in SOURCES["hillmt_mj"].glob("*.py"))
    assert len(top) <= MAX_TOP_LEVEL_MODULES, top


def test_no_test_module_imports_another():
    tests = {p.stem for p in (ROOT / "tests").glob("test_*.py")}
    offenders = []
    for path in (ROOT / "tests").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("tests"):
                if node.module.split(".")[-1] in tests or any(a.name in tests for a in node.names):
                    offenders.append(f"{path.name}: from {node.module} import ...")
    assert offenders == []
