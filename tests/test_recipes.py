"""The recipes in examples/: each trains a few thousand steps and its policy acts in the env.

Marked ``recipe`` (CI runs them; ``-m "not recipe"`` skips them); each skips with the reason
when its library (an extra of pyproject.toml) is absent.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import gtm_gym  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
LONG = "GTMStallRecoveryLongitudinal-v0"
pytestmark = pytest.mark.recipe


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _acts_in_env(policy, env_id: str = LONG, seed: int = 0) -> dict:
    """Run one episode with ``policy(obs_batch) -> actions``; return its episode_metrics."""
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    for _ in range(10_000):
        a = np.asarray(policy(obs[None]), dtype=np.float32).reshape(env.action_space.shape)
        assert np.isfinite(a).all() and env.action_space.contains(np.clip(a, -1, 1))
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            return info["episode_metrics"]
    raise AssertionError("the episode did not end")


def test_cleanrl_ppo_on_the_native_vector_env(tmp_path):
    pytest.importorskip(
        "torch", reason="the CleanRL recipe needs torch: pip install 'gtm-gym[train]'"
    )
    mod = _load("cleanrl_ppo")
    out = tmp_path / "agent.pt"
    args = mod.Args(total_timesteps=2048, num_envs=4, num_steps=256, update_epochs=2, out=str(out))
    res = mod.train(args)
    assert res["steps"] == 2048 and res["episodes"] > 0
    # NEXT_STEP: every end but those at the very last step is followed by a masked reset step
    assert res["episodes"] - args.num_envs <= res["masked_steps"] <= res["episodes"]
    assert np.all(res["obs_var"] > 0) and out.exists()
    m = _acts_in_env(lambda o: mod.act(res, o))
    assert m["duration_s"] > 0 and m["termination_reason"] != "running"
