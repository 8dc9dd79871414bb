"""The examples in the docstrings run (doctest), so the documentation cannot drift.

Every module of gtm_gym and agents/ whose source holds a ``>>>`` example is run; a module
that needs an optional extra is skipped with the reason when it is missing.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NEEDS = {"gtm_gym.envs.sb3": "stable_baselines3", "gtm_gym.rerun": "rerun"}


def _modules_with_examples() -> list[str]:
    names = []
    for path in sorted([*(ROOT / "gtm_gym").rglob("*.py"), *(ROOT / "agents").rglob("*.py")]):
        if ">>>" in path.read_text(encoding="utf-8"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


MODULES = _modules_with_examples()


def test_examples_are_found():
    assert {"gtm_gym.aero", "gtm_gym._atomic", "gtm_gym.envs.views", "agents.baseline"} <= set(
        MODULES
    )


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    for prefix, extra in NEEDS.items():
        if name.startswith(prefix):
            pytest.importorskip(extra, reason=f"{name} needs {extra}")
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
    skipped_only = "doctest: +SKIP" in Path(module.__file__).read_text(encoding="utf-8")
    assert result.attempted > 0 or skipped_only
