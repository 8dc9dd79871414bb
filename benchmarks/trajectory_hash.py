"""A fingerprint of the environments' trajectories, to show a refactor changed no number.

Run ``.venv/bin/python benchmarks/trajectory_hash.py`` on two commits (e.g. in a ``git
worktree``) and compare the printed SHA-256: equal means every observation and reward below
is bit-identical. Covered: both ids as 64-env native vector envs (300 random-action steps,
autoresets included; autoreset mode SAME_STEP, requested explicitly: the mode this hash was
written for, the vector env's only mode before NEXT_STEP became the default) and as single
envs with and without the blend of the aero pieces (600 steps with resets). Not a speed
benchmark; it lives here with the other scripts.

``--perturbed`` prints a second fingerprint, of trajectories with the robustness arguments
on (:data:`PERTURBED`): both ids as 16-env vector envs (300 random-action steps, default
NEXT_STEP autoreset, resets included) and a single env with the first setting (600 steps
with resets), hashing observations, rewards, terminations, truncations and every
``info["perturbation"]`` (the drawn parameters, the aero model, turbulence intensities and
scales, sensor biases).
"""

from __future__ import annotations

import argparse
import hashlib
from typing import Any

import gymnasium as gym
import numpy as np

import gtm_gym  # noqa: F401  (registers the ids)

IDS = ("GTMStallRecovery-v0", "GTMStallRecoveryLongitudinal-v0")

#: the perturbed settings of :func:`perturbed_fingerprint`
PERTURBED: dict[str, dict[str, Any]] = {
    "mixed": {
        "randomize": "strong",
        "turbulence": "moderate",
        "sensor_noise": "moderate",
        "observation_delay_steps": 1,
        "wind": {
            "speed_mps": 6.0,
            "direction_deg": 40.0,
            "gusts": [{"start_s": 0.5, "length_m": 30.0, "u_mps": 2.0, "w_mps": -3.0}],
        },
        "aero": ["cunis2018", "cunis2019"],
    },
    "severe_turbulence": {"turbulence": "severe"},
    "strong_randomisation": {"randomize": "strong", "aero": ["cunis2018", "cunis2019"]},
}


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


def _hash_value(h, value: Any) -> None:
    """Feed a (nested) info value into ``h``: dict keys in sorted order, numbers as float64
    bytes, strings (and object arrays of them) as UTF-8."""
    if isinstance(value, dict):
        for key in sorted(value):
            h.update(str(key).encode())
            _hash_value(h, value[key])
    elif isinstance(value, np.ndarray) and value.dtype == object:
        h.update("\x00".join(str(v) for v in value.tolist()).encode())
    elif isinstance(value, np.ndarray):
        h.update(np.ascontiguousarray(value, dtype=np.float64).tobytes())
    elif isinstance(value, str):
        h.update(value.encode())
    else:
        h.update(np.float64(value).tobytes())


def perturbed_fingerprint() -> str:
    h = hashlib.sha256()
    for name, kwargs in PERTURBED.items():
        for env_id in IDS:
            h.update(f"{name} {env_id}".encode())
            rng = np.random.default_rng(1)
            venv = gym.make_vec(
                env_id, num_envs=16, vectorization_mode="vector_entry_point", **kwargs
            )
            obs, info = venv.reset(seed=7)
            h.update(obs.tobytes())
            _hash_value(h, info["perturbation"])
            for _ in range(300):
                obs, rew, term, trunc, info = venv.step(rng.uniform(-1, 1, venv.action_space.shape))
                for a in (obs, rew, term, trunc):
                    h.update(a.tobytes())
                if "perturbation" in info:
                    h.update(info["_perturbation"].tobytes())
                    _hash_value(h, info["perturbation"])
    for env_id in IDS:
        rng = np.random.default_rng(2)
        env = gym.make(env_id, **PERTURBED["mixed"])
        obs, info = env.reset(seed=11)
        h.update(obs.tobytes())
        _hash_value(h, info["perturbation"])
        for _ in range(600):
            obs, rew, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            h.update(obs.tobytes())
            h.update(np.float64(rew).tobytes())
            h.update(bytes([term, trunc]))
            if term or trunc:
                obs, info = env.reset()
                h.update(obs.tobytes())
                _hash_value(h, info["perturbation"])
    return h.hexdigest()


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--perturbed", action="store_true", help="the fingerprint of the perturbed trajectories"
    )
    args = ap.parse_args()
    print(perturbed_fingerprint() if args.perturbed else fingerprint())
