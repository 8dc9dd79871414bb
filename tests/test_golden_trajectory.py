"""Golden trajectory fingerprint: an unintended change of any number in the envs fails here.

``benchmarks/trajectory_hash.py`` hashes every observation and reward of nominal rollouts of
both ids (64-env vector env, and single envs with and without the aero blend). Refactors must
leave it unchanged, bit for bit.

When the physics, the observation, the reward or the reset draws change ON PURPOSE:
run ``python benchmarks/trajectory_hash.py`` on the new commit, replace ``EXPECTED`` below
with the printed value, and say in the commit message and in CHANGELOG.md what changed
numerically and why (a retrained policy and regenerated result tables may be needed).

``python benchmarks/trajectory_hash.py --perturbed`` does the same for the robustness arguments
(parameter draws, aero model choice and table scaling, wind and gusts, Dryden turbulence,
sensor noise and delay): 16-env vector envs of both ids (300 random-action steps with
autoresets) under the settings of ``PERTURBED`` there, and single envs with everything on;
observations, rewards, terminations, truncations and ``info["perturbation"]``
(``EXPECTED_PERTURBED``).

The values are for float64 on x86-64 Linux (glibc's libm): the test runs only there. They hold
with and without AVX-512: numpy's SIMD loops for arctan2, tan, exp ... (AVX-512 ones differ
from libm in the last bit) are kept out of every trajectory (``gtm_gym.dynamics.frames.arctan2``
and its siblings); checked on an AVX-512 CPU and with them disabled
(``NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL"``).
"""

from __future__ import annotations

import platform
import sys
from pathlib import Path

import pytest
from script_util import load_script

ROOT = Path(__file__).resolve().parents[1]

#: benchmarks/trajectory_hash.py on main e3347cc (the redo to the crossing; issue 11 keeps it).
EXPECTED = "edaa9d7c7c5ea5c92b2175bfe3cdb2eeb7e9317dafff59dff912b1619631c5f4"
#: benchmarks/trajectory_hash.py --perturbed after the ziggurat normals (issue 13's speed).
EXPECTED_PERTURBED = "3fdf4a5e69c2157d4ca6b0afad11ea8554f3ccf383df189d6114d5f02e8dc2f5"


def _load_script():
    return load_script("benchmarks/trajectory_hash.py")


pinned_platform = pytest.mark.skipif(
    not (sys.platform == "linux" and platform.machine() == "x86_64"),
    reason="the golden fingerprint is pinned for x86-64 Linux",
)


@pinned_platform
def test_trajectory_fingerprint_is_unchanged():
    got = _load_script().fingerprint()
    assert got == EXPECTED, (
        f"trajectory fingerprint changed: {got} (expected {EXPECTED}). If the numbers changed "
        "on purpose, update EXPECTED in tests/test_golden_trajectory.py (see its docstring); "
        "otherwise a refactor changed the physics, the observation or the reward."
    )


@pinned_platform
def test_perturbed_trajectory_fingerprint_is_unchanged():
    got = _load_script().perturbed_fingerprint()
    assert got == EXPECTED_PERTURBED, (
        f"perturbed trajectory fingerprint changed: {got} (expected {EXPECTED_PERTURBED}). If "
        "the numbers changed on purpose, update EXPECTED_PERTURBED in "
        "tests/test_golden_trajectory.py; otherwise a change altered the perturbation draws, "
        "the wind, the turbulence, the sensor noise or the physics under them."
    )
