"""Resets never give up on an upset a drawn aircraft cannot fly: another aircraft is drawn.

On the 2018 fit about 93 % of spiral draws start beyond the load-factor limit (its pitch damping
turns the turn's pitch rate into |nz| > 2.5 g), and under strong randomisation some aircraft
cannot fly the spiral at all; seed 10000 + k are the validation seeds a robust training run
failed on with a fixed aircraft per episode.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401

KW = {"scenario": "spiral", "randomize": "strong", "aero": ["cunis2018", "cunis2019"]}


def test_spiral_resets_under_strong_randomisation_always_start():
    env = gym.make("GTMStallRecovery-v0", **KW)
    for seed in range(10000, 10060):
        obs, info = env.reset(seed=seed)
        assert np.all(np.isfinite(obs)) and info["termination_reason"] == "running"


def test_redrawn_aircraft_are_the_same_in_single_and_vector_env():
    venv = gym.make_vec(
        "GTMStallRecovery-v0", num_envs=6, vectorization_mode="vector_entry_point", **KW
    )
    obs, _ = venv.reset(seed=10000)
    env = gym.make("GTMStallRecovery-v0", **KW)
    for i in range(6):
        o, _ = env.reset(seed=10000 + i)
        assert np.array_equal(o, obs[i])
