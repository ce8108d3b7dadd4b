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


def _private_imports(path: Path, name: str) -> list[str]:
    """``name``'s imports of private names (``_x``) from other modules, and of private modules
    (``pkg._x``) from outside the package ``pkg`` that owns them."""
    bad = []
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for full in sorted(_imports(path, name)):
        parts = full.split(".")
        for k, part in enumerate(parts):
            if not part.startswith("_") or part.startswith("__"):
                continue
            owner = ".".join(parts[:k])
            is_module = (ROOT / Path(*parts[: k + 1])).with_suffix(".py").exists()
            if (is_module and package != owner) or (not is_module and owner != name):
                bad.append(f"{name} imports {full}")
    return bad


def test_no_private_name_is_imported_from_another_module() -> None:
    bad = [b for name, path in _modules().items() for b in _private_imports(path, name)]
    assert bad == [], "private names imported across modules:\n" + "\n".join(bad)


#: Each shared need and its one home: a second copy of any of these fails the test.
ONE_HOME = {
    "atomic rename (os.replace / os.rename / Path.rename)": "relopush_gym/files.py",
    "machine description (/proc/cpuinfo, load average, affinity)": "agents/runner/provenance.py",
    "instance-file resolution (paper_instance_path)": "relopush_gym/tasks/instances.py",
    "contact_offset (car.front + box.size / 2)": "relopush_gym/specs.py",
    "the Policy protocol": "agents/policies.py",
}


def _uses(tree: ast.AST) -> set[str]:
    """Which of :data:`ONE_HOME`'s needs a module's code implements itself."""
    keys = list(ONE_HOME)
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            f = node.func
            owner = f.value.id if isinstance(f.value, ast.Name) else ""
            if (owner == "os" and f.attr in ("replace", "rename")) or f.attr == "rename":
                found.add(keys[0])
            if (owner == "os" and f.attr in ("getloadavg", "sched_getaffinity")) or (
                    owner == "platform" and f.attr == "processor"):
                found.add(keys[1])
        if isinstance(node, ast.Constant) and node.value == "/proc/cpuinfo":
            found.add(keys[1])
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "paper_instance_path":
            found.add(keys[2])
        if isinstance(node, ast.FunctionDef) and node.name == "contact_offset":
            found.add(keys[3])
        if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add)
                and getattr(node.left, "attr", "") == "front"
                and isinstance(node.right, ast.BinOp) and isinstance(node.right.op, ast.Div)
                and getattr(node.right.left, "attr", "") == "size"):
            found.add(keys[3])
        if isinstance(node, ast.ClassDef) and node.name == "Policy":
            found.add(keys[4])
    return found


def test_each_shared_helper_has_one_home() -> None:
    bad = [f"{path.relative_to(ROOT)}: {need} (its home is {ONE_HOME[need]})"
           for path in _modules().values()
           for need in _uses(ast.parse(path.read_text()))
           if path.relative_to(ROOT).as_posix() != ONE_HOME[need]]
    assert bad == [], "second copies of shared helpers:\n" + "\n".join(bad)


def test_the_one_home_check_sees_a_copy() -> None:
    copy = ast.parse("import os\ndef f(a, b):\n    os.replace(a, b)\n"
                     "def g(car, box):\n    return car.front + box.size / 2.0\n")
    assert _uses(copy) == {next(iter(ONE_HOME)), "contact_offset (car.front + box.size / 2)"}


@pytest.mark.parametrize("package", ["relopush_gym", "planners", "agents", "agents.expert",
                                     "agents.datasets", "agents.imitation", "agents.rl",
                                     "agents.runner", "planners.push_reach", "planners.validate"])
def test_public_api_names_resolve(package: str) -> None:
    import importlib

    module = importlib.import_module(package)
    assert module.__all__, f"{package} exports nothing"
    missing = [n for n in module.__all__ if getattr(module, n, None) is None]
    assert missing == []


def test_the_main_names_are_exported() -> None:
    import agents
    import relopush_gym

    assert {"ReloPushEnv", "ReloPushReachEnv", "Scenario", "load_instances"} <= set(
        relopush_gym.__all__)
    assert {"ReloPushExpert", "evaluate", "run_episode", "parse_policy"} <= set(agents.__all__)


def test_only_the_simulated_car_imports_the_env() -> None:
    # The real car is an actor: only SimCar (the env as a car) and the simulated car node
    # may build an env; the rest of agents.car works on a bare CarInterface.
    allowed = {"agents.car.sim", "agents.car.sim_node"}
    bad = []
    for name, path in _modules().items():
        if not name.startswith("agents.car") or name in allowed:
            continue
        text = path.read_text()
        deps = _imports(path, name)
        env_modules = ("relopush_gym.envs.relopush_env", "relopush_gym.envs.reach_env",
                       "relopush_gym.envs.registration")
        if "gymnasium" in text or "gym.make" in text or any(
                d.startswith(env_modules) for d in deps):
            bad.append(name)
    assert bad == []
