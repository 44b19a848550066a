"""The package's shape: no import circle anywhere in ``rwd_env``, lazy imports included."""

from __future__ import annotations

import ast
from pathlib import Path

import rwd_env

PKG = Path(rwd_env.__file__).parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PKG.rglob("*.py")}


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports, at any depth of its code (a function's
    lazy import counts: it closes the same circle, later). ``from pkg import name`` points
    at ``pkg.name`` where that is a module, else at ``pkg``."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative import
                    here = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    up = here[:len(here) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    targets.append(sub if sub in mods else base)
            for t in targets:
                if t in mods and t != mod:
                    graph[mod].add(t)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as a list of modules (first == last), or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_import_walk_sees_a_planted_circle():
    """The checker itself: a two-module circle and a three-module one are found."""
    assert find_cycle({"a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_the_import_walk_reads_the_package():
    """The graph has the edges the code has (so an empty graph cannot pass the test)."""
    g = import_graph()
    assert "rwd_env.envs.observation" in g["rwd_env.envs.core"]
    assert "rwd_env.envs.action" in g["rwd_env.deploy.runner"]


def test_no_import_circle_in_the_package():
    """No module of rwd_env imports, directly or through others, a module that imports it."""
    cycle = find_cycle(import_graph())
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def test_the_library_does_not_import_its_report_scripts():
    """rwd_env.experiments sits beside the library: no module outside it imports it."""
    g = import_graph()
    users = sorted(m for m, deps in g.items() if not m.startswith("rwd_env.experiments")
                   and any(d.startswith("rwd_env.experiments") for d in deps))
    assert users == []


def test_the_c_backend_satisfies_the_physics_protocol():
    """MujocoBackend has every member of rwd_env.seam.PhysicsBackend."""
    from rwd_env.model import load_model
    from rwd_env.physics import MujocoBackend
    from rwd_env.seam import PhysicsBackend

    assert isinstance(MujocoBackend([load_model("floor")], 1), PhysicsBackend)
