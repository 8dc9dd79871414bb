"""No name with a leading underscore is used outside the package that owns it.

The packages: ``gtm_gym.aero``, ``gtm_gym.dynamics``, ``gtm_gym.envs``, ``gtm_gym.rerun``,
``agents`` and ``examples``; the root modules (``gtm_gym._atomic``, ``gtm_gym.cli``, ...) are
the package ``gtm_gym``, whose private helpers its subpackages may use (a subpackage is inside
its parent), while ``agents`` and ``examples`` may not. ``tests/`` and ``benchmarks/`` are
allowed white-box access (pyproject's per-file SLF001 ignores) and are not scanned.

Three forms are found with ``ast``:

- ``from X import _name`` and imports through a private module (``from a._b import c``,
  ``import a._b``), owner: the package of X;
- ``module._name`` where ``module`` is bound to a project module by an import, owner: that
  module's package;
- ``obj._name`` (also ``self._name`` and ``getattr(obj, "_name")``) where the name is defined
  (assigned, a def or a class, or ``self._name = ...``) only in packages other than the user's.
  A name no project module defines belongs to a third-party library and is not this test's
  concern (ruff's SLF001 flags those); a name the user's own package defines is taken as its own.
"""

from __future__ import annotations

import ast
import functools
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = (
    "gtm_gym.aero",
    "gtm_gym.dynamics",
    "gtm_gym.envs",
    "gtm_gym.rerun",
    "gtm_gym",
    "agents",
    "examples",
)
#: Files another engineer is editing now (agents/oracle.py; agents/make_results.py, also
#: being edited, has no violation); their violations are fixed after that work merges.
PENDING: set[str] = set()


def package_of(module: str) -> str:
    """The package (from :data:`PACKAGES`) that a dotted module name belongs to."""
    for pkg in PACKAGES:
        if module == pkg or module.startswith(pkg + "."):
            return pkg
    raise ValueError(f"{module} is in none of {PACKAGES}")


def inside(user_pkg: str, owner_pkg: str) -> bool:
    """A user may use its own package's private names, and gtm_gym.* those of gtm_gym."""
    return user_pkg == owner_pkg or user_pkg.startswith(owner_pkg + ".")


def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__") and name != "_"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_files() -> dict[str, Path]:
    files = [p for d in ("gtm_gym", "agents", "examples") for p in (ROOT / d).rglob("*.py")]
    return {module_name(p): p for p in files if "__pycache__" not in p.parts}


def _resolve_from(module: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    base = node.module or ""
    if not node.level:
        return base
    pkg = module.split(".") if is_pkg else module.split(".")[:-1]
    pkg = pkg[: len(pkg) - node.level + 1]
    return ".".join([*pkg, base] if base else pkg)


def defined_names(tree: ast.AST) -> set[str]:
    """Private names a module defines: assignments (module, class body), defs, classes,
    ``self._x = ...``, and identifiers in strings (attributes set by name, e.g. the packed
    views ``setattr(self, "_X", ...)``)."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif (
            isinstance(node, ast.Attribute)
            and isinstance(node.ctx, ast.Store)
            and isinstance(node.value, ast.Name)
            and node.value.id in ("self", "cls")
        ):
            names.add(node.attr)  # not obj._x = ...: that is a use of obj's name
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value.isidentifier():
                names.add(node.value)
    return {n for n in names if is_private(n)}


class Use:
    def __init__(self, where: str, line: int, what: str, owner: str) -> None:
        self.where, self.line, self.what, self.owner = where, line, what, owner

    def __str__(self) -> str:
        return f"{self.where}:{self.line}: {self.what} (owner {self.owner})"


class _Scanner:
    """The private uses of one module (see :func:`private_uses`)."""

    def __init__(
        self, module: str, modules: set[str], definers: dict[str, set[str]], where: str
    ) -> None:
        self.module, self.modules, self.definers, self.where = module, modules, definers, where
        self.user = package_of(module)
        self.bound: dict[str, str] = {}  # local name -> project module it is bound to
        self.imported: set[str] = set()  # local names imported from another package's modules
        self.found: list[Use] = []

    def foreign(self, owner: str) -> bool:
        return not inside(self.user, owner)

    def add(self, line: int, what: str, owner: str) -> None:
        self.found.append(Use(self.where, line, what, owner))

    def owner_module(self, mod: str) -> str | None:
        """The nearest project module a dotted name lies in (a.b.c -> a.b if c is a name)."""
        while mod and mod not in self.modules:
            mod = mod.rpartition(".")[0]
        return mod or None

    def check_path(self, dotted: str, line: int) -> None:
        """An import path through a private module beyond the user's reach."""
        parts = dotted.split(".")
        k = next((k for k, part in enumerate(parts) if is_private(part)), None)
        if k is None:
            return
        owner_mod = self.owner_module(".".join(parts[:k]) or parts[0])
        if owner_mod and self.foreign(package_of(owner_mod)):
            self.add(line, f"import of {dotted}", package_of(owner_mod))

    def imports(self, node: ast.Import | ast.ImportFrom) -> None:
        if isinstance(node, ast.Import):
            for a in node.names:
                self.check_path(a.name, node.lineno)
                if self.owner_module(a.name):
                    head = a.name.split(".")[0]
                    self.bound[a.asname or head] = a.name if a.asname else head
            return
        base = _resolve_from(self.module, self.where.endswith("__init__.py"), node)
        base_mod = self.owner_module(base)
        if base_mod is None:
            return
        self.check_path(base, node.lineno)
        owner = package_of(base_mod)
        for a in node.names:
            if f"{base}.{a.name}" in self.modules:
                self.bound[a.asname or a.name] = f"{base}.{a.name}"
            elif self.foreign(owner):
                self.imported.add(a.asname or a.name)  # a class or function of another package
            if is_private(a.name) and self.foreign(owner):
                self.add(node.lineno, f"from {base} import {a.name}", owner)

    def attribute(self, value: ast.expr, attr: str, line: int) -> None:
        if not is_private(attr):
            return
        # module._name: the owner is the module the chain names
        chain: list[str] = []
        v = value
        while isinstance(v, ast.Attribute):
            chain.append(v.attr)
            v = v.value
        if isinstance(v, ast.Name) and v.id in self.bound:
            dotted = ".".join([self.bound[v.id], *reversed(chain)])
            if dotted in self.modules:
                if self.foreign(package_of(dotted)):
                    self.add(line, f"{dotted}.{attr}", package_of(dotted))
                return
        # obj._name: the owner is whichever packages define the name
        owners = self.definers.get(attr, set())
        if owners and all(self.foreign(o) for o in owners):
            self.add(line, f"{ast.unparse(value)}.{attr}", ", ".join(sorted(owners)))

    def foreign_selves(self, tree: ast.AST) -> set[int]:
        """ids of the ``self``/``cls`` names inside classes with a base from another package.

        Elsewhere ``self._name`` is the class's own name or a third-party base's (SB3's
        ``VecEnv._seeds``).
        """
        out: set[int] = set()
        for cls in (n for n in ast.walk(tree) if isinstance(n, ast.ClassDef)):
            if any(isinstance(b, ast.Name) and b.id in self.imported for b in cls.bases):
                out |= {
                    id(n)
                    for n in ast.walk(cls)
                    if isinstance(n, ast.Name) and n.id in ("self", "cls")
                }
        return out

    def run(self, tree: ast.AST) -> list[Use]:
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                self.imports(node)
        selves = self.foreign_selves(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute):
                v = node.value
                if not (isinstance(v, ast.Name) and v.id in ("self", "cls")) or id(v) in selves:
                    self.attribute(v, node.attr, node.lineno)
            elif (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id in ("getattr", "setattr", "hasattr", "delattr")
                and len(node.args) >= 2
                and isinstance(node.args[1], ast.Constant)
                and isinstance(node.args[1].value, str)
            ):
                self.attribute(node.args[0], node.args[1].value, node.lineno)
        return self.found


def private_uses(
    module: str,
    source: str,
    modules: set[str],
    definers: dict[str, set[str]],
    where: str = "",
) -> list[Use]:
    """Every use in ``source`` (module ``module``) of a private name owned by another package.

    ``modules``: the project's module names; ``definers``: private name -> the packages whose
    modules define it; ``where``: the file, for messages.
    """
    return _Scanner(module, modules, definers, where).run(ast.parse(source))


@functools.cache
def _scan() -> dict[str, list[Use]]:
    """Private uses across packages, per project file (relative path)."""
    files = project_files()
    sources = {m: p.read_text(encoding="utf-8") for m, p in files.items()}
    definers: dict[str, set[str]] = {}
    for m, src in sources.items():
        for n in defined_names(ast.parse(src)):
            definers.setdefault(n, set()).add(package_of(m))
    out: dict[str, list[Use]] = {}
    for m, p in files.items():
        rel = p.relative_to(ROOT).as_posix()
        out[rel] = private_uses(m, sources[m], set(files), definers, rel)
    return out


def test_the_scanner_finds_each_form():
    """Each form in a made-up module is found (else the scan below would pass vacuously)."""
    modules = {"gtm_gym", "gtm_gym._atomic", "gtm_gym.envs", "gtm_gym.envs.core", "agents.x"}
    definers = {"_X": {"gtm_gym.envs"}, "_own": {"agents"}, "_both": {"agents", "gtm_gym.envs"}}
    src = textwrap.dedent(
        """
        import gtm_gym.envs.core as core
        from gtm_gym.envs import core as c2
        from gtm_gym.envs.core import _step, public
        from gtm_gym._atomic import write_atomic
        import gtm_gym
        core._kernel
        c2._kernel
        gtm_gym.envs.core._kernel
        env._X
        getattr(env, "_X")
        env._own
        env._both
        env._unknown_to_the_project
        core.public
        class Mine:
            def f(self):
                self._X
        class Sub(public):
            def f(self):
                self._X
                self._own
        """
    )
    found = sorted(u.what for u in private_uses("agents.x", src, modules, definers))
    assert found == sorted(
        [
            "from gtm_gym.envs.core import _step",
            "import of gtm_gym._atomic",
            "gtm_gym.envs.core._kernel",
            "gtm_gym.envs.core._kernel",
            "gtm_gym.envs.core._kernel",
            "env._X",
            "env._X",
            "self._X",
        ]
    ), found
    # Inside the owner's package everything is allowed, and gtm_gym.* may use the root's
    # private helpers; only the names that agents alone defines are then foreign.
    own = sorted(u.what for u in private_uses("gtm_gym.envs.single", src, modules, definers))
    assert own == ["env._own"], own


def test_what_counts_as_defining_a_name():
    src = textwrap.dedent(
        """
        _a = 1
        def _b(_arg): pass
        class _C:
            _d = 2
            def f(self):
                self._e = 3
                other._f = 4
                setattr(self, "_g", 5)
        """
    )
    assert defined_names(ast.parse(src)) == {"_a", "_b", "_C", "_d", "_e", "_g"}


def test_the_scan_covers_the_project():
    files = _scan()
    assert {"gtm_gym/envs/single.py", "agents/evaluate.py", "gtm_gym/rerun/recorder.py"} <= set(
        files
    )
    assert any(f.startswith("examples/") for f in files)
    assert PENDING <= set(files)


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(
            f, marks=pytest.mark.xfail(reason="fixed after the oracle work merges", strict=True)
        )
        if f in PENDING
        else f
        for f in sorted(p.relative_to(ROOT).as_posix() for p in project_files().values())
    ],
)
def test_no_private_name_used_outside_its_package(path):
    uses = _scan()[path]
    assert not uses, "private names used outside their package:\n" + "\n".join(map(str, uses))
