"""gtm_gym.envs.threads: the parallel vector env starts numba's OpenMP pool with passive
waiting (idle workers sleep instead of spinning between steps), leaves the process
environment as it was, and leaves a user's own wait policy alone. Each case runs in a fresh
process (libgomp reads its settings once, when it is loaded); the policy in force is read
back from libgomp itself (``omp_display_env``, OpenMP 5.1): the spin count before an idle
worker sleeps, 0 with passive waiting, 300000 by default."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import ctypes, os, sys
import gymnasium as gym
import numba
import gtm_gym  # noqa: F401
venv = gym.make_vec("GTMStallRecovery-v0", num_envs=4, vectorization_mode="vector_entry_point",
                    parallel=True)
venv.reset(seed=0)
venv.step(venv.action_space.sample() * 0.0)
print("LAYER", numba.threading_layer(), flush=True)
print("ENV", os.environ.get("OMP_WAIT_POLICY"), os.environ.get("GOMP_SPINCOUNT"), flush=True)
from gtm_gym.envs import threads
print("AGAIN", threads.start_thread_pool(), flush=True)
lib = ctypes.CDLL("libgomp.so.1")  # the one numba loaded
print("DISPLAY", hasattr(lib, "omp_display_env"), flush=True)
sys.stderr.flush()
if hasattr(lib, "omp_display_env"):
    lib.omp_display_env(1)  # verbose: GOMP_SPINCOUNT too
"""


def _run(env: dict) -> tuple[dict, str]:
    e = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    e.update(env, PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="2")
    res = subprocess.run(
        [sys.executable, "-c", CHILD],
        env=e,
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        timeout=600,
    )
    out = {line.split()[0]: line.split()[1:] for line in res.stdout.splitlines() if line}
    if out["LAYER"] != ["omp"]:
        pytest.skip(f"numba's threading layer here is {out['LAYER']}, not OpenMP")
    if out["DISPLAY"] != ["True"]:
        pytest.skip("this libgomp has no omp_display_env (OpenMP 5.1)")
    return out, res.stderr


# (checked in the child: in this process another libgomp may be loaded, e.g. torch's)
pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="GNU libgomp: Linux")


def test_parallel_vector_env_starts_the_pool_with_passive_waiting():
    out, display = _run({})
    assert "GOMP_SPINCOUNT = '0'" in display
    assert out["ENV"] == ["None", "None"]  # the process environment is as it was
    assert out["AGAIN"] == ["False"]  # a running pool keeps its policy


def test_a_user_wait_policy_is_left_alone():
    out, display = _run({"OMP_WAIT_POLICY": "ACTIVE"})
    assert "OMP_WAIT_POLICY = 'ACTIVE'" in display
    assert "GOMP_SPINCOUNT = '0'" not in display
    assert out["ENV"] == ["ACTIVE", "None"]
    out, display = _run({"GOMP_SPINCOUNT": "1000"})
    assert "GOMP_SPINCOUNT = '1000'" in display
