"""The layout's rules, read from the code: imports point agents -> planners -> relopush_gym.

Every module of the four packages is parsed (nothing is imported or run) and every import,
including lazy imports inside functions and ``TYPE_CHECKING`` blocks, is checked against the
layer order; the module import graph must have no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Each package and the packages it may import from (besides itself).
ALLOWED = {
    "relopush_gym": set(),
    "planners": {"relopush_gym"},
    "agents": {"planners", "relopush_gym"},
    "scripts": {"agents", "planners", "relopush_gym"},
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in ALLOWED for p in (ROOT / pkg).rglob("*.py")}


def _imports(path: Path, name: str) -> set[str]:
    """Absolute names of the project modules that ``path`` imports."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".")[: len(name.split(".")) - node.level + is_pkg]
                base = ".".join([*anchor, base] if base else anchor)
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in out if m.split(".")[0] in ALLOWED}


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    return {name: {m for m in _imports(path, name) if m in mods and m != name}
            for name, path in mods.items()}


def test_imports_point_one_way() -> None:
    bad = [f"{src} imports {dst}" for src, dsts in _graph().items() for dst in dsts
           if dst.split(".")[0] != src.split(".")[0]
           and dst.split(".")[0] not in ALLOWED[src.split(".")[0]]]
    assert bad == [], "imports against agents -> planners -> relopush_gym:\n" + "\n".join(bad)


def test_no_import_cycles() -> None:
    graph = _graph()
    # A package's __init__ that lazily re-exports its own modules is not an import edge of
    # its children: drop child -> ancestor-package edges, which Python resolves first anyway.
    edges = {src: {d for d in dsts if not src.startswith(d + ".")} for src, dsts in graph.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node)


def test_test_module_basenames_are_unique() -> None:
    # tests/ has no __init__.py files: pytest imports each test module by its basename, so
    # two files of one name in different folders fail collection ("import file mismatch").
    names = sorted(p.name for p in (ROOT / "tests").rglob("test_*.py"))
    assert sorted(set(names)) == names, sorted({n for n in names if names.count(n) > 1})
