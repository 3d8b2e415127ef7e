"""The package layering: every import of every module (top level, inside functions and
under TYPE_CHECKING alike) goes from a package to one below it, and no two packages
import each other; inside a package no modules import each other in a circle. The table
is the architecture; a new package gets a row here."""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import trajgen

SRC = Path(trajgen.__file__).parent

LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors",),
    ("angles", "trajectory", "exitcodes", "text", "cpus"),
    ("sim",),
    ("robots",),
    ("perception", "viz", "llm", "prompts", "sandbox"),
    ("agent",),
    ("tasks",),
    ("environments",),
    ("baselines",),
    ("wiring",),
    ("bench",),
    ("report", "mcpserver", "export"),
    ("packs",),
    ("cli", "api", "gym"),
    ("trajgen", "__main__"),
)
"""Packages (and top-level modules) from the bottom up: each may import only packages in
rows below its own (lower index), never one in its own row or above."""

ALLOWED_UP: dict[tuple[str, str], str] = {}
"""Known imports against the layering, each with its reason; an entry no longer needed
fails the test, so the list only shrinks."""

FORBIDDEN: dict[str, tuple[str, ...]] = {
    "agent": ("sim", "tasks", "baselines", "environments", "wiring", "bench"),
}
"""What a package must not import even though it lies below (the loop over protocols
only: no simulator, no tasks)."""


def _package(path: Path) -> str:
    rel = path.relative_to(SRC)
    if rel.parts == ("__init__.py",):
        return "trajgen"
    return rel.parts[0].removesuffix(".py")


def _imports() -> dict[tuple[str, str], list[str]]:
    """(from package, to package) -> the modules with such an import (any scope)."""
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for path in sorted(SRC.rglob("*.py")):
        src = _package(path)
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                parts = name.split(".")
                if parts[0] != "trajgen" or len(parts) < 2:
                    continue
                dst = parts[1]
                if dst != src:
                    edges[(src, dst)].append(str(path.relative_to(SRC)))
    return edges


def _rank() -> dict[str, int]:
    return {name: i for i, row in enumerate(LAYERS) for name in row}


def test_every_package_has_a_layer() -> None:
    packages = {_package(p) for p in SRC.rglob("*.py")}
    missing = packages - set(_rank())
    assert not missing, f"packages without a row in LAYERS: {sorted(missing)}"


def test_imports_go_down_the_layers_only() -> None:
    rank = _rank()
    edges = _imports()
    wrong = [
        f"{a} -> {b} ({', '.join(sorted(set(files)))})"
        for (a, b), files in sorted(edges.items())
        if rank[b] >= rank[a] and (a, b) not in ALLOWED_UP
    ]
    assert not wrong, "imports against the layering:\n" + "\n".join(wrong)
    stale = [k for k in ALLOWED_UP if k not in edges]
    assert not stale, f"ALLOWED_UP entries no longer needed: {stale}"


def test_the_loop_imports_no_simulator_and_no_tasks() -> None:
    edges = _imports()
    for package, banned in FORBIDDEN.items():
        found = [
            f"{package} -> {b}: {edges[(package, b)]}" for b in banned if (package, b) in edges
        ]
        assert not found, "\n".join(found)


def test_no_two_packages_import_each_other() -> None:
    edges = _imports()
    graph: dict[str, set[str]] = defaultdict(set)
    for a, b in edges:
        if (a, b) not in ALLOWED_UP:
            graph[a].add(b)
    seen: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, path: list[str]) -> bool:
        seen[node] = 1
        for nxt in sorted(graph[node]):
            if seen.get(nxt) == 1:
                cycle.extend([*path, node, nxt])
                return True
            if nxt not in seen and visit(nxt, [*path, node]):
                return True
        seen[node] = 2
        return False

    for start in sorted(graph):
        if start not in seen and visit(start, []):
            break
    assert not cycle, f"import cycle between packages: {' -> '.join(cycle)}"


def test_the_check_sees_imports_inside_functions_and_type_checking_blocks() -> None:
    edges = _imports()
    assert ("cli", "report") in edges  # cli imports report only inside a command
    assert edges[("cli", "mcpserver")] == ["cli/app.py"]  # inside the mcp command


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _module_imports() -> dict[str, set[str]]:
    """module -> the trajgen modules it imports (any scope, TYPE_CHECKING included).
    `from a.b import c` imports the module a.b.c when there is one, else a.b."""
    paths = {_module_name(p): p for p in SRC.rglob("*.py")}
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, *([node.module] if node.module else [])])
                subs = [f"{base}.{a.name}" for a in node.names]
                targets = [t for t in subs if t in paths]
                if len(targets) < len(subs):
                    targets.append(base)
            else:
                continue
            graph[name].update(t for t in targets if t in paths and t != name)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import circle of graph (its modules in order, the first repeated), or []."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str]:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return []

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return []


def test_no_import_circle_inside_a_package() -> None:
    graph = _module_imports()
    inside = {
        a: {b for b in targets if b != "trajgen" and b.split(".")[1] == a.split(".")[1]}
        for a, targets in graph.items()
        if a != "trajgen"
    }
    cycle = _cycle(inside)
    assert not cycle, f"import circle inside a package: {' -> '.join(cycle)}"


def test_the_circle_check_sees_type_checking_imports_and_finds_a_circle() -> None:
    graph = _module_imports()
    assert "trajgen.agent.config" in graph["trajgen.agent.modes"]  # under TYPE_CHECKING only
    # `from trajgen.tasks import measures` imports the module, not the package's __init__
    assert "trajgen.tasks.measures" in graph["trajgen.tasks.criteria"]
    assert "trajgen.tasks" not in graph["trajgen.tasks.criteria"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []
