"""A fingerprint of the environments' trajectories, to show a refactor changed no number.

Run ``.venv/bin/python benchmarks/trajectory_hash.py`` on two commits (e.g. in a ``git
worktree``) and compare the printed SHA-256: equal means every observation and reward below
is bit-identical. Covered: both ids as 64-env native vector envs (300 random-action steps,
autoresets included; autoreset mode SAME_STEP, requested explicitly: the mode this hash was
written for, the vector env's only mode before NEXT_STEP became the default) and as single
envs with and without the blend of the aero pieces (600 steps with resets). Not a speed
benchmark; it lives here with the other scripts.
"""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)

IDS = ("GTMStallRecovery-v0", "GTMStallRecoveryLongitudinal-v0")


def fingerprint() -> str:
    h = hashlib.sha256()
    for env_id in IDS:
        rng = np.random.default_rng(0)
        venv = gym.make_vec(
            env_id, num_envs=64, vectorization_mode="vector_entry_point", autoreset_mode="same_step"
        )
        venv.reset(seed=3)
        for _ in range(300):
            obs, rew, *_ = venv.step(rng.uniform(-1, 1, venv.action_space.shape))
            h.update(obs.tobytes())
            h.update(rew.tobytes())
        for blend_deg in (0.0, 2.0):
            env = gym.make(env_id, blend_width_deg=blend_deg)
            env.reset(seed=5)
            for _ in range(600):
                obs, rew, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
                h.update(obs.tobytes())
                h.update(np.float64(rew).tobytes())
                if term or trunc:
                    env.reset()
    return h.hexdigest()


if __name__ == "__main__":
    print(fingerprint())
