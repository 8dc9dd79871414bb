"""Ray RLlib on the native vector env: the data it stores, and gtm-train --engine rllib.

Needs ``gtm-gym[rllib]`` (skipped otherwise). Ray pins its own Gymnasium (1.2.2 for Ray
2.61), so CI runs this file from a separate environment (see ``.ci/run``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ray.rllib", reason="needs Ray RLlib: pip install 'gtm-gym[rllib]'")

import gymnasium as gym

import gtm_gym  # noqa: F401

LONG = "GTMStallRecoveryLongitudinal-v0"
ALT = gym.make(LONG).unwrapped.observation_names.index("altitude_change")


def _episodes(mode: str):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    cfg = (
        PPOConfig()
        .environment(
            f"gtm_gym:{LONG}", env_config={"max_episode_seconds": 1.0, "autoreset_mode": mode}
        )
        .env_runners(
            num_env_runners=0,
            num_envs_per_env_runner=3,
            gym_env_vectorize_mode="vector_entry_point",
        )
    )
    runner = SingleAgentEnvRunner(config=cfg)
    eps = [e for e in runner.sample(num_timesteps=200, random_actions=True) if e.is_done]
    runner.stop()
    assert len(eps) >= 6
    return eps


def test_rllib_stores_no_reset_observation_as_an_episodes_last():
    """A reset observation has altitude change exactly 0 (it is measured from the reset);
    the last observation of an episode never has. In the default mode (NEXT_STEP, what
    RLlib assumes) no finished episode ends on a reset observation and each has its steps;
    the same check catches SAME_STEP, where RLlib stores the next episode's reset observation
    as the last one of every episode."""
    for e in _episodes("next_step"):
        obs = np.asarray(e.get_observations())
        assert obs[0, ALT] == 0.0 and obs[-1, ALT] != 0.0
        # one stored step per env step: the episode's own duration at 20 Hz
        duration = e.get_infos(-1)["episode_metrics"]["duration_s"]
        assert len(e) == round(duration * 20)
    bad = _episodes("same_step")
    assert all(np.asarray(e.get_observations())[-1, ALT] == 0.0 for e in bad)


@pytest.mark.recipe
def test_gtm_train_engine_rllib_then_gtm_eval(tmp_path):
    """PPO on RLlib with two env runners from a training YAML: metrics.csv in the SB3
    engine's format, a checkpoint that gtm-eval evaluates, a policy that acts."""
    import yaml

    from agents import evaluate as ev
    from agents import train

    cfg = {
        "env_id": LONG,
        "env_kwargs": {"scenario": "mixed", "info": "minimal"},
        "algo": "ppo",
        "n_envs": 2,
        "n_timesteps": 1024,
        "seed": 0,
        "eval": {"freq": 512, "n_episodes": 2, "scenarios": ["deep_stall"], "seed": 10000},
        "hyperparams": {
            "n_steps": 128,
            "batch_size": 256,
            "n_epochs": 2,
            "policy_kwargs": {"net_arch": [32, 32]},
        },
    }
    path = tmp_path / "rl.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "runs"
    assert (
        train.main(
            [
                "--engine",
                "rllib",
                "--config",
                str(path),
                "--out",
                str(out),
                "--num-env-runners",
                "2",
            ]
        )
        == 0
    )
    (run,) = out.iterdir()
    header = (run / "metrics.csv").read_text().splitlines()[0]
    assert header == ",".join(train.METRICS_FIELDS)
    rows = (run / "metrics.csv").read_text().splitlines()[1:]
    assert len(rows) == 2 and int(rows[-1].split(",")[0]) >= 1024
    assert (run / "checkpoint" / "rllib_checkpoint.json").is_file()
    suite = {"env_id": LONG, "env_kwargs": {}, "scenarios": {"deep_stall": [0, 1]}}
    report = ev.run_suite(str(run), suite, None, plots=False)
    eps = report["episodes"]["deep_stall"]
    assert len(eps) == 2 and all(m["duration_s"] > 0 for m in eps)
    predict, _, _ = ev.resolve_policy(str(run), LONG)
    a = predict(np.zeros((3, 11), np.float32))
    assert a.shape == (3, 2) and np.all(np.abs(a) <= 1.0)


def test_checkpoint_dir_not_mistaken(tmp_path):
    from agents import evaluate as ev

    with pytest.raises(ev.PolicyLoadError):
        ev.resolve_policy(str(tmp_path), LONG)  # neither SB3 nor RLlib files


ROOT = Path(__file__).resolve().parents[1]
