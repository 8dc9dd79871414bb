"""An untrained Stable-Baselines3 policy folder (model.zip, vecnormalize.pkl, config.yaml), as
a training run leaves it, for tests of the tools that fly a policy with its run's env arguments."""

from __future__ import annotations

from pathlib import Path

import yaml


def write_untrained_policy(folder: Path, env_id: str, env_kwargs: dict) -> Path:
    """A PPO ``MlpPolicy`` built (not trained) on ``env_id`` with ``env_kwargs``, saved in
    ``folder`` with its observation normalisation and a ``config.yaml`` naming both."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from gtm_gym.envs.sb3 import make_sb3_vec_env

    venv = VecNormalize(make_sb3_vec_env(env_id, num_envs=2, seed=0, **env_kwargs))
    PPO("MlpPolicy", venv, n_steps=8, batch_size=8, device="cpu").save(folder / "model.zip")
    venv.save(folder / "vecnormalize.pkl")
    venv.close()
    cfg = {"env_id": env_id, "algo": "ppo", "normalize": True, "env_kwargs": dict(env_kwargs)}
    (folder / "config.yaml").write_text(yaml.safe_dump(cfg))
    return folder
