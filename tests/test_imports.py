"""The package's import graph has no cycles, and no module but ``__init__.py`` sits at the package top.

The layers (runtime < gp < tasks < envs < rl < baselines < evaluation < analysis < api) are
import-linter's contract in ``pyproject.toml``, run by ``scripts/test.sh``; it cannot see a cycle
inside one layer, which :func:`test_no_import_cycles` does. :func:`test_an_upward_import_breaks_the_layers`
checks that the contract fails where it should.

The graph is read from the source (``ast``), every ``import`` of a ``revolverl`` module an edge,
those inside functions included (a lazy import hides a cycle, it does not remove it). ``from
pkg import name`` is an edge to the submodule ``pkg.name`` when there is one, else to ``pkg``.
"""

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "revolverl"
TOP_LEVEL_ALLOWED = {"__init__.py"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PKG.rglob("*.py"):
        parts = path.relative_to(PKG.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the revolverl modules it imports (anywhere in its source)."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, base] if base else up)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            for t in targets:
                while t and t not in modules and "." in t:
                    t = t.rpartition(".")[0]
                if t in modules and t != name and t.startswith("revolverl"):
                    graph[name].add(t)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    graph = import_graph()
    assert len(graph) > 50 and "revolverl.gp.vm" in graph["revolverl.gp.compile"]  # the walk sees the package
    assert cycles(graph) == []


def test_the_walk_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_at_the_package_top_but_init():
    assert {p.name for p in PKG.glob("*.py")} <= TOP_LEVEL_ALLOWED


def test_an_upward_import_breaks_the_layers(tmp_path):
    """import-linter keeps the contract on the package as it is, and breaks it on a copy with one upward import."""
    lint = Path(sys.executable).with_name("lint-imports")
    config = PKG.parent / "pyproject.toml"
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    shutil.copytree(PKG, tmp_path / "revolverl", ignore=shutil.ignore_patterns("__pycache__"))
    ok = subprocess.run([lint, "--config", config, "--no-cache"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert ok.returncode == 0 and "1 kept, 0 broken" in ok.stdout, ok.stdout[-2000:]
    files = tmp_path / "revolverl" / "runtime" / "files.py"
    files.write_text(files.read_text() + "\nfrom revolverl.api import config  # an upward import\n")
    broken = subprocess.run([lint, "--config", config, "--no-cache"], capture_output=True, text=True, env=env,
                            cwd=tmp_path)  # fmt: skip
    assert broken.returncode != 0 and "revolverl.runtime is not allowed to import revolverl.api" in broken.stdout
