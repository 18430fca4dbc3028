"""The import contract of STYLE.md (#25, item 4), read off the sources with ``ast``.

* The core (systems, prognostics, control, supervision, simulation, analysis) imports
  nothing from app, plants, experiments, the CLI or the bench, in-function imports included;
  it imports plotting only inside a method named ``plot`` (a result's ``plot()``).
* plotting never imports app.
* Imports that run when a module is loaded (module level, outside ``if TYPE_CHECKING:``)
  form no circle anywhere in the package.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src" / "prolong"
CORE = {"systems", "prognostics", "control", "supervision", "simulation", "analysis"}
ABOVE_CORE = {"app", "plants", "experiments", "cli", "bench", "__main__"}


def _module(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports(path: Path) -> Iterator[tuple[str, int, bool, str | None]]:
    """(imported module, line, at load time, enclosing function) for every import."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    if not path.is_relative_to(SRC):  # (the checker's own test)
        package = "prolong.analysis"
    elif path.name == "__init__.py":
        package = _module(path)
    else:
        package = _module(path).rpartition(".")[0]

    def visit(node: ast.AST, load_time: bool, function: str | None) -> Iterator:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for sub in child.orelse:
                    yield from visit(sub, load_time, function)
                continue  # annotations only: never run
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                yield from visit(child, False, child.name)
                continue
            if isinstance(child, ast.Import):
                for alias in child.names:
                    yield alias.name, child.lineno, load_time, function
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    target = ".".join([*base, child.module] if child.module else base)
                else:
                    target = child.module or ""
                yield target, child.lineno, load_time, function
                for alias in child.names:  # `from prolong import app` names a package
                    yield f"{target}.{alias.name}", child.lineno, load_time, function
            yield from visit(child, load_time, function)

    yield from visit(tree, True, None)


FILES = sorted(SRC.rglob("*.py"))
MODULES = {_module(f) for f in FILES}


def _known(target: str) -> str | None:
    """The prolong module ``target`` names (itself or its package), None if not prolong's."""
    while target and target not in MODULES:
        target = target.rpartition(".")[0]
    return target or None


CHECKED = [f for f in FILES if _room(_module(f)) in CORE | {"plotting"}]


def _violations(path: Path, room: str) -> list[str]:
    bad = []
    for target, line, _, function in _imports(path):
        target_room = _room(target) if target.startswith("prolong.") else ""
        if room in CORE and target_room in ABOVE_CORE:
            bad.append(f"line {line}: {target}")
        if room in CORE and target_room == "plotting" and function != "plot":
            bad.append(f"line {line}: {target} outside a plot() method")
        if room == "plotting" and target_room == "app":
            bad.append(f"line {line}: {target}")
    return bad


@pytest.mark.parametrize("path", CHECKED, ids=lambda p: str(p.relative_to(SRC)))
def test_the_core_imports_nothing_above_it(path):
    assert _violations(path, _room(_module(path))) == []


def test_no_circle_of_imports_at_load_time():
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for path in FILES:
        me = _module(path)
        for target, _, load_time, _ in _imports(path):
            known = _known(target) if target.startswith("prolong") else None
            if load_time and known and known != me:
                graph[me].add(known)
    # a package's __init__ re-exports its modules: an arrow into a package is one into its
    # __init__, and that one's arrows lead on: Tarjan's strongly connected components
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    circles: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                connect(w)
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
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    # a package importing its own modules from __init__ is not a circle of rooms
    circles = [c for c in circles if not all(m == c[0] or m.startswith(c[0] + ".") for m in c)]
    assert circles == []


def test_the_contract_sees_a_violation(tmp_path):
    """The checker is not blind: the core's imports of app and of plotting outside plot(),
    in functions or under TYPE_CHECKING's else, are found; plot()'s and annotations' not."""
    bad = tmp_path / "x.py"
    bad.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from prolong.app import scenario\n"
        "def f():\n    from prolong.app.runner import run_scenario\n"
        "class R:\n    def plot(self):\n        from prolong.plotting import figures\n"
        "    def save(self):\n        from prolong.plotting import figures\n"
    )
    found = _violations(bad, "analysis")
    assert found == [
        "line 5: prolong.app.runner",
        "line 5: prolong.app.runner.run_scenario",
        "line 10: prolong.plotting outside a plot() method",
        "line 10: prolong.plotting.figures outside a plot() method",
    ]
