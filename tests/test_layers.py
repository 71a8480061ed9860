"""The package's layers: no module imports from a layer above its own, and no import cycle.

Every ``import`` counts, also those inside functions and under ``TYPE_CHECKING``: a lazy
import up the layers is still a dependency up the layers. The layers, lowest first, are those
of the README's architecture section (docs/architecture.md).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "hsplan"

#: Layer of each top-level module or package of hsplan (a module may import from its own
#: layer and below). ``robot_check`` builds a checker and a reachability map for a robot
#: config, so it sits with ``problem``, which assembles the same layers.
LAYERS = {
    "_version": 0,
    "defaults": 0,
    "lazy": 0,
    "errors": 0,
    "io": 0,
    "limits": 0,
    "interrupt": 0,
    "config": 1,
    "robot": 2,
    "world": 3,
    "regions": 4,
    "problem": 5,
    "robot_check": 5,
    "planning": 6,
    "trajectory": 7,
    "figures": 7,
    "bench": 8,
    "viewer": 8,
    "api": 9,
    "cli": 10,
    "__main__": 11,
    "": 12,  # hsplan/__init__.py: the public surface, over everything
}

#: Inside planning: the engine knows no planner, and the planners know no registry.
PLANNING = {
    "engine": 0,
    "result": 0,
    "verify": 0,
    "simplify": 1,
    "base": 1,
    "carry": 1,
    "changes": 1,
    "planners": 2,
    "run": 2,
    "tasks": 2,
    "roadmaps": 2,
}


def _modules(package: Path = PACKAGE) -> dict[str, Path]:
    found = {}
    for path in package.rglob("*.py"):
        parts = path.relative_to(package.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


def _graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    modules = _modules(package)

    def owner(name: str) -> str:
        while name not in modules:
            name = name.rpartition(".")[0]
        return name

    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps |= {owner(a.name) for a in node.names if a.name.split(".")[0] == "hsplan"}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                if node.module.split(".")[0] != "hsplan":
                    continue
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    deps.add(full if full in modules else owner(node.module))
            elif isinstance(node, ast.ImportFrom) and node.level:
                raise AssertionError(f"{path}: relative import; hsplan imports absolutely")
        graph[name] = deps - {name}
    return graph


def _layer(name: str) -> tuple[int, int]:
    parts = name.split(".")[1:]
    top = parts[0] if parts else ""
    inner = PLANNING.get(parts[1], 3) if top == "planning" and len(parts) > 1 else 3
    return LAYERS[top], inner


def test_every_module_has_a_layer() -> None:
    for name in _modules():
        _layer(name)  # a KeyError names a new top-level module: give it a layer


def _imports_up(graph: dict[str, set[str]]) -> list[str]:
    return [
        f"{name} -> {dep}"
        for name, deps in sorted(graph.items())
        for dep in sorted(deps)
        if _layer(dep) > _layer(name)
    ]


def _cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle of the graph (empty: none)."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    trail: list[str] = []

    def visit(name: str) -> None:
        state[name] = 1
        trail.append(name)
        for dep in sorted(graph[name]):
            if state.get(dep) == 1:
                raise _Cycle([*trail[trail.index(dep) :], dep])
            if dep not in state:
                visit(dep)
        trail.pop()
        state[name] = 2

    try:
        for name in sorted(graph):
            if name not in state:
                visit(name)
    except _Cycle as found:
        return found.args[0]
    return []


class _Cycle(Exception):
    pass


def test_no_module_imports_from_a_higher_layer() -> None:
    up = _imports_up(_graph())
    assert not up, "imports up the layers:\n" + "\n".join(up)


def test_no_import_cycle() -> None:
    cycle = _cycle(_graph())
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_the_checks_find_a_lazy_import_up_and_a_cycle(tmp_path: Path) -> None:
    """On a made-up package: regions' former lazy import of problem, and two modules that
    import each other (one of them under TYPE_CHECKING)."""
    package = tmp_path / "hsplan"
    (package / "regions").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "regions" / "__init__.py").write_text("")
    (package / "regions" / "regions.py").write_text(
        "def compute():\n    from hsplan.problem import Problem\n"
    )
    (package / "problem.py").write_text("from hsplan.regions import regions\n")
    (package / "errors.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from hsplan.io import write\n"
    )
    (package / "io.py").write_text("import hsplan.errors\n")
    graph = _graph(package)
    assert _imports_up(graph) == ["hsplan.regions.regions -> hsplan.problem"]
    assert _cycle(graph) in (
        ["hsplan.errors", "hsplan.io", "hsplan.errors"],
        ["hsplan.problem", "hsplan.regions.regions", "hsplan.problem"],
    )
