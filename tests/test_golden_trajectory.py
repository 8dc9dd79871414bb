"""Golden trajectory fingerprint: an unintended change of any number in the envs fails here.

``benchmarks/trajectory_hash.py`` hashes every observation and reward of nominal rollouts of
both ids (64-env vector env, and single envs with and without the aero blend). Refactors must
leave it unchanged, bit for bit.

When the physics, the observation, the reward or the reset draws change ON PURPOSE:
run ``python benchmarks/trajectory_hash.py`` on the new commit, replace ``EXPECTED`` below
with the printed value, and say in the commit message and in CHANGELOG.md what changed
numerically and why (a retrained policy and regenerated result tables may be needed).

The value is for float64 on x86-64 Linux with the pinned numpy/numba (libm and numpy's SIMD
trigonometry may differ in the last bit on other platforms): the test runs only there.
"""

from __future__ import annotations

import importlib.util
import platform
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: benchmarks/trajectory_hash.py on main e3347cc (the redo to the crossing; issue 11 keeps it).
EXPECTED = "edaa9d7c7c5ea5c92b2175bfe3cdb2eeb7e9317dafff59dff912b1619631c5f4"


def _load_script():
    spec = importlib.util.spec_from_file_location(
        "trajectory_hash", ROOT / "benchmarks" / "trajectory_hash.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.skipif(
    not (sys.platform == "linux" and platform.machine() == "x86_64"),
    reason="the golden fingerprint is pinned for x86-64 Linux",
)
def test_trajectory_fingerprint_is_unchanged():
    got = _load_script().fingerprint()
    assert got == EXPECTED, (
        f"trajectory fingerprint changed: {got} (expected {EXPECTED}). If the numbers changed "
        "on purpose, update EXPECTED in tests/test_golden_trajectory.py (see its docstring); "
        "otherwise a refactor changed the physics, the observation or the reward."
    )
