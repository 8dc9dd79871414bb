"""The import structure: layers import one way and no module takes part in a cycle.

Layers, low to high: the package root helpers (``gtm_gym``, ``gtm_gym._atomic``, ...),
``gtm_gym.aero``, ``gtm_gym.dynamics``, ``gtm_gym.envs``, then ``gtm_gym.rerun`` and
``gtm_gym.policies``, then ``agents``, then the command line ``gtm_gym.cli`` (and
``gtm_gym.warmup``, which compiles every layer's kernels). A module may
import its own layer and lower ones. The one upward import is
:data:`LAZY_UPWARD`: ``render_mode="human"`` loads the optional rerun scene inside
``render()``, never at import time.

Two checks: the imports written in the sources (``ast``: module level, inside functions, and
modules named by a string constant such as ``importlib.import_module("...")``, an entry point
or a lazy export table; ``gtm_gym_agents`` is the installed name of ``agents``) and what
importing each layer in a fresh interpreter actually loads.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: (importer, imported): allowed upward imports, each inside a function or named by a string
#: (loaded on use): the human-mode scene, and the registered entry points (``gym.make`` loads
#: them).
LAZY_UPWARD = {
    ("gtm_gym.envs.render", "gtm_gym.rerun.scene"),
    ("gtm_gym", "gtm_gym.envs.single"),
    ("gtm_gym", "gtm_gym.envs.vector"),
}


def layer(module: str) -> int:
    """The layer of a project module (higher may import lower)."""
    parts = module.split(".")
    if parts[0] == "agents":
        return 6
    sub = parts[1] if len(parts) > 1 else ""
    return {
        "aero": 1,
        "dynamics": 2,
        "envs": 3,
        "rerun": 4,
        "policies": 4,
        "cli": 7,
        "warmup": 7,
    }.get(sub, 0)


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _project_name(module: str) -> str:
    """The repository's name of a module: the installed ``gtm_gym_agents`` is ``agents/``."""
    head, dot, rest = module.partition(".")
    return f"agents{dot}{rest}" if head == "gtm_gym_agents" else module


def _project_modules() -> dict[str, Path]:
    files = [*(ROOT / "gtm_gym").rglob("*.py"), *(ROOT / "agents").rglob("*.py")]
    return {_module_name(p): p for p in files if "__pycache__" not in p.parts}


def _imports(name: str, path: Path, modules: dict[str, Path]) -> list[tuple[str, bool]]:
    """(imported project module, at module level?) for every import statement of a file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    found: list[tuple[str, bool]] = []

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = top and not isinstance(
                child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)
            )
            at_top = top
            if isinstance(child, ast.Import):
                targets = [_project_name(a.name) for a in child.names]
            elif isinstance(child, ast.ImportFrom):
                base = _project_name(child.module or "")
                if child.level:
                    pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                    pkg = pkg[: len(pkg) - child.level + 1]
                    base = ".".join([*pkg, base] if base else pkg)
                # `from pkg import sub` imports the submodule pkg.sub when there is one
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                    for a in child.names
                ]
            elif (
                isinstance(child, ast.Constant)
                and isinstance(child.value, str)
                and _project_name(child.value.split(":")[0]) in modules
                and not name.startswith(child.value + ".")  # its own package's data files
            ):
                # a module named by a string (importlib, entry points, lazy export tables):
                # loaded on use, so counted as an import inside a function
                targets, at_top = [_project_name(child.value.split(":")[0])], False
            else:
                visit(child, inner)
                continue
            for t in targets:
                # the nearest project module that the target names (a.b.c -> a.b if c is a name)
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t != name:
                    found.append((t, at_top))

    visit(tree, True)
    return found


def _graph() -> dict[str, list[tuple[str, bool]]]:
    modules = _project_modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_the_graph_sees_the_known_imports():
    """The walker finds both kinds of import (else the checks below would pass vacuously)."""
    g = _graph()
    assert ("gtm_gym.dynamics.kernels", True) in g["gtm_gym.envs.core"]
    assert ("gtm_gym.rerun.scene", False) in g["gtm_gym.envs.render"]
    assert ("gtm_gym.envs.render", False) in g["gtm_gym.envs.single"]
    assert ("gtm_gym.rerun.recorder", False) in g["gtm_gym.rerun"]  # the lazy export table
    assert ("gtm_gym.envs.single", False) in g["gtm_gym"]  # an entry point string
    assert len(g) >= 30


def test_the_walker_sees_installed_names_and_strings(tmp_path):
    """``gtm_gym_agents`` is ``agents``; a module named in a string is a lazy edge."""
    src = tmp_path / "fake.py"
    src.write_text(
        "import gtm_gym_agents.evaluate\n"
        "def f():\n"
        "    import importlib\n"
        "    return importlib.import_module('gtm_gym.rerun.scene')\n",
        encoding="utf-8",
    )
    found = _imports("gtm_gym.envs.fake", src, _project_modules())
    assert found == [("agents.evaluate", True), ("gtm_gym.rerun.scene", False)]


def test_no_upward_import():
    bad = []
    for mod, edges in _graph().items():
        for target, top in edges:
            if layer(target) <= layer(mod):
                continue
            if not top and (mod, target) in LAZY_UPWARD:
                continue
            bad.append(f"{mod} -> {target}" + ("" if top else " (inside a function)"))
    assert not bad, "imports from a lower layer to a higher one:\n" + "\n".join(bad)


def test_no_import_cycle():
    """No cycle, counting lazy (function-level) imports too: each is an edge when used.

    Importing ``a.b.c`` first runs the packages ``a.b`` (their ``__init__``): an import
    also counts as importing each enclosing package of the target that does not enclose
    the importer (those are loaded before it anyway), so a cycle through a package's
    exports shows up here. The :data:`LAZY_UPWARD` imports are left out: each runs only
    when a higher layer's feature is used, after the importer's layer has loaded fully.
    """
    g: dict[str, set[str]] = {}
    for mod, edges in _graph().items():
        own = {".".join(mod.split(".")[:k]) for k in range(1, mod.count(".") + 2)}
        targets = set()
        for t, top in edges:
            if not top and (mod, t) in LAZY_UPWARD:
                continue
            targets.add(t)
            parts = t.split(".")
            targets |= {".".join(parts[:k]) for k in range(2, len(parts))} - own
        g[mod] = targets
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def dfs(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(g.get(m, ())):
            if t == "gtm_gym":  # the root runs before every module; it imports no layer
                continue
            if state.get(t) == 1:
                cycles.append(" -> ".join([*stack[stack.index(t) :], t]))
            elif t not in state:
                dfs(t)
        stack.pop()
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            dfs(m)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


_PROBE = """
import importlib, json, pkgutil, sys
pkg = importlib.import_module(sys.argv[1])
names = [sys.argv[1]]
if hasattr(pkg, "__path__"):
    names += [m.name for m in pkgutil.walk_packages(pkg.__path__, sys.argv[1] + ".")]
for n in names:
    importlib.import_module(n)
print(json.dumps(sorted(m for m in sys.modules if m.split(".")[0] in ("gtm_gym", "agents"))))
"""


@pytest.mark.parametrize(
    "package", ["gtm_gym.aero", "gtm_gym.dynamics", "gtm_gym.envs", "gtm_gym.rerun"]
)
def test_importing_a_layer_loads_nothing_above_it(package):
    """In a fresh interpreter, importing every module of a layer loads no higher layer."""
    if package == "gtm_gym.rerun":
        pytest.importorskip("rerun", reason="gtm_gym.rerun needs rerun-sdk")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, package],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        check=True,
    ).stdout
    loaded = json.loads(out.splitlines()[-1])
    assert package in loaded
    higher = [m for m in loaded if layer(m) > layer(package)]
    assert not higher, f"importing {package} loaded {higher}"


def test_rendering_live_does_not_load_the_recorder():
    """The human-mode scene is importable without the file recorder (and its env imports)."""
    pytest.importorskip("rerun", reason="gtm_gym.rerun needs rerun-sdk")
    code = "import sys, gtm_gym.rerun.scene; print('gtm_gym.rerun.recorder' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        check=True,
    ).stdout
    assert out.split()[-1] == "False"
