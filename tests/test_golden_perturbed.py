"""Golden fingerprint of perturbed trajectories: an unintended change of any number of the
robustness arguments (parameter draws, aero model choice and table scaling, wind and gusts,
Dryden turbulence, sensor noise and delay) fails here.

``python benchmarks/trajectory_hash.py --perturbed`` hashes the observations, rewards,
terminations, truncations and ``info["perturbation"]`` of 16-env vector envs of both ids
(300 random-action steps with autoresets) under three settings (see ``PERTURBED`` there:
everything on with both fits, severe turbulence, strong randomisation with both fits) and of
single envs with everything on (600 steps with resets). Speed work on the reset path must
leave it unchanged, bit for bit, as ``tests/test_golden_trajectory.py`` does for the nominal
envs.

When the perturbations change ON PURPOSE: run the script with ``--perturbed`` on the new
commit, replace ``EXPECTED`` below, and say in the commit message and in CHANGELOG.md what
changed numerically and why.

The value is for float64 on x86-64 Linux with the pinned numpy/numba: the test runs only there.
"""

from __future__ import annotations

import importlib.util
import platform
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: benchmarks/trajectory_hash.py --perturbed on main 194c2c8 (before the compiled reset path).
EXPECTED = "5d5d587cf45570508a1161e5ce9fcf867bff02e1bdefed6d40c82242d002a482"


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
def test_perturbed_trajectory_fingerprint_is_unchanged():
    got = _load_script().perturbed_fingerprint()
    assert got == EXPECTED, (
        f"perturbed trajectory fingerprint changed: {got} (expected {EXPECTED}). If the "
        "numbers changed on purpose, update EXPECTED in tests/test_golden_perturbed.py (see "
        "its docstring); otherwise a change altered the perturbation draws, the wind, the "
        "turbulence, the sensor noise or the physics under them."
    )
