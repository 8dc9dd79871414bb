"""A small fuzz of the vector env: random, bang-bang and held actions, both ids, every
scenario. No exception, nothing non-finite, peaks within physical bounds (issue 12).

``benchmarks/fuzz.py`` runs the same at scale and prints endings by reason."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401
from gtm_gym.envs import scenarios

IDS = {"full": "GTMStallRecovery-v0", "longitudinal": "GTMStallRecoveryLongitudinal-v0"}
CASES = [(v, s) for v in IDS for s in scenarios.available() if v in scenarios.load(s).variants]
N_ENVS, N_STEPS = 16, 80
# Bounds: with the episode ended at the first physics step past a limit (5 ms), nz overshoots
# the failure limits (-1, 2.5 g) by a fraction of a g; 10 g is far outside both that and
# anything a 26 kg airframe flies. Observations: rates below the integrator's 50 rad/s bail.
NZ_BOUND_G = 10.0
OBS_BOUND = 60.0


@pytest.mark.parametrize(("variant", "scenario"), CASES)
def test_fuzz_vector_env(variant, scenario):
    venv = gym.make_vec(
        IDS[variant],
        num_envs=N_ENVS,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        parallel=False,
        autoreset_mode="same_step",
    )
    shape = venv.action_space.shape
    ends = []
    for k, kind in enumerate(("uniform", "bang", "held")):
        rng = np.random.default_rng(k)
        obs, _ = venv.reset(seed=100 * k)
        held = rng.uniform(-1, 1, shape)
        for _ in range(N_STEPS):
            if kind == "uniform":
                a = rng.uniform(-1, 1, shape)
            elif kind == "bang":
                a = np.where(rng.random(shape) < 0.5, -1.0, 1.0)
            else:
                a = held
            obs, rew, term, trunc, info = venv.step(a)
            assert np.isfinite(obs).all() and np.isfinite(rew).all()
            assert np.abs(obs).max() < OBS_BOUND
            done = np.flatnonzero(term | trunc)
            if done.size:
                fo = info["final_obs"][done]
                assert np.isfinite(fo).all() and np.abs(fo).max() < OBS_BOUND
                m = info["final_info"]["episode_metrics"]
                for i in done:
                    ends.append(m["termination_reason"][i])
                    assert -NZ_BOUND_G <= m["nz_min"][i] <= m["nz_max"][i] <= NZ_BOUND_G
                    assert m["peak_alpha_deg"][i] <= 90.0
                    assert np.isfinite(m["altitude_loss_m"][i]) and m["altitude_loss_m"][i] >= 0
                if kind == "held":
                    held[done] = rng.uniform(-1, 1, (done.size, shape[1]))
    assert ends, "no episode ended"
    assert ends.count("non_finite") <= 0.01 * len(ends)
