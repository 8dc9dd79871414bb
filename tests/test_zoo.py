"""Plain SB3 loading (the README's code), the Zoo export, and training with the RL Zoo."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="needs gtm-gym[train]")

ROOT = Path(__file__).resolve().parents[1]
LONG = "GTMStallRecoveryLongitudinal-v0"


def test_readme_plain_sb3_loading_code_flies(capfd):
    text = (ROOT / "agents" / "pretrained" / "README.md").read_text()
    block = re.search(r"<!-- sb3-loading.*?```python\n(.*?)```", text, re.S).group(1)
    cwd = os.getcwd()
    try:
        os.chdir(ROOT)
        exec(compile(block, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    # the shipped policy recovers every deep stall of the frozen suite (RESULTS.md)
    assert capfd.readouterr().out.strip().splitlines()[-1] == "success"


def test_zoo_export_layout_and_statistics(tmp_path):
    from agents import evaluate as ev
    from agents.export_zoo import export

    log = export(ROOT / "agents" / "pretrained" / "longitudinal", tmp_path)
    assert log == tmp_path / "ppo" / f"{LONG}_1"
    assert (log / f"{LONG}.zip").read_bytes() == (
        ROOT / "agents" / "pretrained" / "longitudinal" / "model.zip"
    ).read_bytes()
    zoo = pytest.importorskip("rl_zoo3.utils", reason="the Zoo check needs gtm-gym[zoo]")
    hyper, stats_path = zoo.get_saved_hyperparams(str(log / LONG), test_mode=True)
    assert hyper["normalize_kwargs"] == {"norm_obs": True, "norm_reward": False}
    env = zoo.create_test_env(
        LONG, n_envs=1, stats_path=stats_path, seed=0, should_render=False, hyperparams=hyper
    )
    _, norm, _ = ev.resolve_policy(str(ROOT / "agents" / "pretrained" / "longitudinal"), LONG)
    np.testing.assert_allclose(env.obs_rms.mean, norm.mean)  # the Zoo applies the statistics
    assert env.training is False


@pytest.mark.recipe
def test_rl_zoo_trains_from_the_zoo_config(tmp_path):
    pytest.importorskip("rl_zoo3", reason="needs the RL Zoo: pip install 'gtm-gym[zoo]'")
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        LONG,
        "-conf",
        str(ROOT / "configs" / "zoo" / "ppo.yml"),
        "--gym-packages",
        "gtm_gym",
        "-n",
        "2048",
        "-f",
        str(tmp_path),
        "--seed",
        "0",
        "--eval-freq",
        "-1",
        "--hyperparams",
        "n_envs:4",
        "n_steps:256",
        "batch_size:256",
    ]
    subprocess.run(cmd, check=True, timeout=1200, capture_output=True, cwd=ROOT)
    (log,) = (tmp_path / "ppo").iterdir()
    assert (log / LONG / "vecnormalize.pkl").is_file()
    from stable_baselines3 import PPO

    model = PPO.load(log / f"{LONG}.zip", device="cpu")
    import gymnasium as gym

    env = gym.make(LONG)
    obs, _ = env.reset(seed=0)
    for _ in range(2000):
        a, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(np.clip(a, -1, 1).astype(np.float32))
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert info["episode_metrics"]["duration_s"] > 0
